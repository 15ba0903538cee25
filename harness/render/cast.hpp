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

}  // namespace drc
