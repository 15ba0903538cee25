// Sort-last rendering on MPI (built only with -DDRC_MPI=ON).
//
// Each of the P ranks owns a slab of the volume along the original z axis, z in [z0, z1) with
// z0 = floor(r * n2 / P), generated or read by that rank alone (raw files: only the slab's bytes
// are read; every other source is made whole by the rank and cropped, so its peak memory is the
// whole volume). It casts the GLOBAL FR rays of the view (harness/core/view.hpp: the same w, a1,
// a2, c and k ranges as one process) through its slab only: each ray's span clipped to the slab (a
// contiguous run of x, because the original z is monotonic along every ray) and walked with
// FrWalker from the clipped entry, so every voxel is tested by exactly one rank along exactly
// one ray. The partial ray images are combined on rank 0 by MPI_Reduce with a user-defined
// operation: first_hit keeps the record of minimal discrete depth (depth is strictly increasing
// along a ray, so that is the global first hit), mip the maximal value (ties: minimal depth, the
// first occurrence), xray sums (exact in int64 for integer voxels without attenuation). Rank 0
// then runs the single-process image stages (finish_screen) on the combined ray image.
// No halo is needed: the image stages' z-buffer normals use the ray image only; the volume
// gradient normals (--normals gradient) and composite (an ordered blend) are refused.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "harness/core/kernel.hpp"
#include "harness/core/screen.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/effects.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/verify.hpp"

namespace drc {

/// True when this process was started by mpirun/mpiexec (Open MPI, MPICH/PMI or PMIx variables).
bool launched_by_mpi();

/// RAII MPI_Init_thread / MPI_Finalize.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

struct MpiRenderJob {
  VolumeSource source;
  IVec3 direction{};
  Vec3 up{0, 0, 0};
  int screen_size = 0;
  std::string kernel = default_kernel().name;
  RenderParams params;
  ParallelOptions parallel;
  ImageEffects effects;
  int repeat = 1;
  bool verify = false;
};

/// What rank 0 gets back; other ranks get root = false and nothing else.
struct MpiRenderResult {
  bool root = false;
  Dims dims{};
  DType dtype = DType::u8;
  double load_s = 0;  // slowest rank's brick load
  Frame frame;        // the combined ray image, finished by finish_screen (rank 0)
  Screen screen;
  StageTimes stages;
  std::vector<double> frame_s;  // per timed frame, rank 0's wall clock from a barrier
  double first_frame_s = 0;
  nlohmann::json mpi;  // ranks, slabs, bytes, per-phase seconds, visits tested
  bool verified = true;
  std::string first_bad;
  nlohmann::json verification;  // the visits block entries of --verify
};

/// Collective over MPI_COMM_WORLD: every rank must call it with the same job. Throws (on every
/// rank alike, with the first failing rank's message) on bad input; the message is the same
/// one-line text the single-process path gives.
MpiRenderResult mpi_render(const MpiSession& session, const MpiRenderJob& job);

}  // namespace drc
