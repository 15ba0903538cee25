// Running a kernel over its index space on oneTBB, and the image stages after it (normals,
// geometric correction onto the screen, Lambert shading with a headlight).
#pragma once
#include <oneapi/tbb/global_control.h>

#include <memory>
#include <string>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/render/effects.hpp"

namespace drc {

enum class Partitioner { automatic, simple, fixed };  // tbb auto_, simple_, static_partitioner
Partitioner parse_partitioner(const std::string& s);  // "auto" | "simple" | "static"
const char* partitioner_name(Partitioner p);

struct ParallelOptions {
  std::int64_t grain = 16;  // blocked_range2d grain along both axes
  Partitioner partitioner = Partitioner::automatic;
};

/// Caps oneTBB at n threads while alive (n <= 0: no cap).
class ThreadLimit {
 public:
  explicit ThreadLimit(int n);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  std::unique_ptr<tbb::global_control> control_;
};
/// Threads oneTBB will use now.
int active_threads();

struct Frame {
  RayImage rays;       // ray-space kernels only
  ScreenImage screen;  // every kernel
  Counters counters;
};

/// The timed part: runs the kernel over every tile of its index space in parallel. Counters are
/// kept per thread and summed after the loop. Buffers must be reset (see prepare_frame).
void cast(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
          FrameBuffers& buffers, Counters& counters);

/// Sizes and clears the frame's buffers for the kernel's index space (first-hit buffers only).
void prepare_frame(const KernelInfo& kernel, const View& view, const Screen& screen, Frame& frame);
/// The same plus the buffers of in.params.projection.
void prepare_frame(const KernelInfo& kernel, const KernelInput& in, Frame& frame);

/// How many times each image stage ran since the last reset (a test spy: a stage that was not
/// requested must never run). Not thread-safe; frames are finished one at a time.
struct StageInvocations {
  std::uint64_t normals = 0, warp = 0, shade = 0;
};
const StageInvocations& stage_invocations();
void reset_stage_invocations();

/// The image stages after the cast: for ray-space kernels per-ray normals by forward differences
/// of the discrete z-buffer (as 3D hit positions), then nearest-ray geometric correction onto the
/// screen (§5); for pixel-space kernels normals from forward differences of the screen depth
/// unless the kernel computed its own; then Lambert shading with a headlight.
/// `effects` picks the normal estimate, the warp and the shading; `times` receives each stage's
/// seconds.
void finish_screen(const KernelInfo& kernel, const KernelInput& in, Frame& frame,
                   const ImageEffects& effects = {}, StageTimes* times = nullptr);

/// Fills what a projection needs from the volume when the caller left it out: composite without a
/// transfer function gets default_transfer_function(the volume's maximum value).
void complete_params(RenderParams& params, const Volume& volume);

/// The projection's value per ray for --ray-image: first_hit the discrete depth (-1: no hit), mip
/// the maximum, xray the sum, composite the accumulated opacity (0 for rays missing the volume).
std::vector<float> ray_projection_values(const RayImage& rays, Projection p);

/// Runs the kernel's preparation if it has one (null otherwise).
std::shared_ptr<const void> prepare_kernel(const KernelInfo& kernel, const Volume& volume,
                                           const View& view, const RenderParams& params);

/// cast + finish_screen. If `in.prepared` is null and the kernel has a preparation, it is run
/// first (untimed callers only; timed callers prepare once and pass it in). `visits` non-null
/// selects the kernels' verification path.
Frame render_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                   VisitCounts* visits = nullptr, const ImageEffects& effects = {},
                   StageTimes* times = nullptr);

/// The z-buffer point of ray (k1, k2): the point of the ray's real line (§5) at the depth of its
/// hit voxel (normalized major coordinate hit_x), original frame. Forward differences of these
/// points over the ray grid are forward differences of the discrete z-buffer.
Vec3 zbuffer_point(const View& view, std::int64_t k1, std::int64_t k2, std::int64_t hit_x);

/// Continuous ray coordinates (k1, k2) of a screen point (original frame): the real line through
/// it along d meets the normalized plane x = 0 at (0, -k1, -k2) (§5).
std::array<double, 2> ray_coordinates(const View& view, const Vec3& p);

/// Nearest FR ray of a screen point given in the original frame (§5).
std::array<std::int64_t, 2> nearest_ray(const View& view, const Vec3& p);

}  // namespace drc
