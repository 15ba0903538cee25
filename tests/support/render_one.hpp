// One frame of a kernel named by the test, prepared as drc render prepares it, on `threads`
// oneTBB threads (the peer-kernel tests compare such frames pixel by pixel).
#pragma once
#include <string>

#include "harness/render/render.hpp"

namespace drc::test {

inline Frame render(const std::string& kernel_name, const Volume& volume, const View& view,
                    const Screen& screen, const RenderParams& params, int threads = 1) {
  const KernelInfo& kernel = find_kernel(kernel_name);
  const ThreadLimit limit(threads);
  const auto prepared = prepare_kernel(kernel, volume, view, params);
  const KernelInput in{volume, view, screen, params, prepared.get()};
  return render_frame(kernel, in, ParallelOptions{});
}

}  // namespace drc::test
