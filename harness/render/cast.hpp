// The parallel cast: a kernel run over every tile of its index space on oneTBB, with counters kept
// per thread and summed after the loop, and the controls of that loop (thread cap, grain,
// partitioner). The image stages that turn its frame into a screen are harness/render/stages.hpp.
#pragma once
#include <oneapi/tbb/global_control.h>

#include <memory>
#include <string>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"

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

/// The timed part: runs the kernel over every tile of its index space in parallel. Counters are
/// kept per thread and summed after the loop. Buffers must be reset (see prepare_frame).
void cast(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
          FrameBuffers& buffers, Counters& counters);

/// Runs the kernel's preparation if it has one (null otherwise).
std::shared_ptr<const void> prepare_kernel(const KernelInfo& kernel, const Volume& volume,
                                           const View& view, const RenderParams& params);

/// A kernel's prepared object kept across the frames (and `drc run`'s cases) of one volume: get()
/// hands back the kept object when the same kernel made it for the same volume and the kernel's
/// `serves` accepts the new view and params (fr_slice's layout: every view of its class and every
/// threshold; fr_bits' bit slices: its class and binarized threshold), else builds the new object
/// from the kept one where the kernel can (`prepare_from`: fr_bits keeps its slice copy across a
/// threshold change), else drops it and prepares anew. The caller clears it when the volume
/// changes.
class PreparedCache {
 public:
  std::shared_ptr<const void> get(const KernelInfo& kernel, const Volume& volume, const View& view,
                                  const RenderParams& params);
  /// Whether the last get() reused the kept object (nothing was prepared).
  bool reused() const { return reused_; }
  /// Whether the last get() built its object from the kept one (KernelInfo::prepare_from).
  bool derived() const { return derived_; }
  void clear();

 private:
  const KernelInfo* kernel_ = nullptr;
  const Volume* volume_ = nullptr;
  const void* voxels_ = nullptr;  // the volume's buffer: a new volume at the same address differs
  std::shared_ptr<const void> prepared_;
  bool reused_ = false, derived_ = false;
};

}  // namespace drc
