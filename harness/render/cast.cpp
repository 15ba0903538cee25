#include "harness/render/cast.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>

#include <algorithm>
#include <stdexcept>

#include "harness/core/projection.hpp"

namespace drc {

void check_kernel_projection(const KernelInfo& kernel, const RenderParams& params) {
  if ((kernel.projections & projection_bit(params.projection)) == 0) {
    std::string served;
    for (Projection p :
         {Projection::first_hit, Projection::mip, Projection::xray, Projection::composite}) {
      if (kernel.projections & projection_bit(p))
        served += (served.empty() ? "" : ", ") + std::string(projection_name(p));
    }
    throw std::invalid_argument(fmt::format("kernel {} cannot compute projection {}: it serves {}",
                                            kernel.name, projection_name(params.projection),
                                            served));
  }
  if (params.projection == Projection::xray && !(params.attenuation >= 0.0)) {
    throw std::invalid_argument("xray attenuation must be >= 0");
  }
  if (params.projection == Projection::composite) {
    params.transfer.check();
    if (!(params.opacity_threshold > 0.0)) {
      throw std::invalid_argument("opacity threshold must be > 0 (> 1: no early termination)");
    }
  }
}

Partitioner parse_partitioner(const std::string& s) {
  if (s == "auto") return Partitioner::automatic;
  if (s == "simple") return Partitioner::simple;
  if (s == "static") return Partitioner::fixed;
  throw std::invalid_argument(
      fmt::format("unknown partitioner '{}': expected auto, simple or static", s));
}

const char* partitioner_name(Partitioner p) {
  switch (p) {
    case Partitioner::automatic:
      return "auto";
    case Partitioner::simple:
      return "simple";
    case Partitioner::fixed:
      return "static";
  }
  return "?";
}

ThreadLimit::ThreadLimit(int n) {
  if (n > 0) {
    control_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                     static_cast<std::size_t>(n));
  }
}
ThreadLimit::~ThreadLimit() = default;

int active_threads() {
  return static_cast<int>(
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

void cast(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
          FrameBuffers& buffers, Counters& counters) {
  if (parallel.grain < 1) throw std::invalid_argument("grain must be >= 1");
  check_kernel_projection(kernel, in.params);
  std::int64_t r0, r1, c0, c1;
  if (kernel.space == IndexSpace::rays) {
    r0 = in.view.k1_min();
    r1 = in.view.k1_max() + 1;
    c0 = in.view.k2_min();
    c1 = in.view.k2_max() + 1;
  } else {
    r0 = 0;
    r1 = in.screen.height;
    c0 = 0;
    c1 = in.screen.width;
  }
  if (kernel.whole_frame) {
    counters = {};
    kernel.run(in, Tile{r0, r1, c0, c1}, buffers, counters);
    return;
  }
  using Range = tbb::blocked_range2d<std::int64_t>;
  // A range is split while it is larger than its grain: a kernel of whole rows gets the width.
  const auto col_grain = kernel.whole_rows
                             ? static_cast<std::size_t>(std::max<std::int64_t>(1, c1 - c0))
                             : static_cast<std::size_t>(parallel.grain);
  const Range range(r0, r1, static_cast<std::size_t>(parallel.grain), c0, c1, col_grain);
  tbb::enumerable_thread_specific<Counters> per_thread;
  auto body = [&](const Range& r) {
    const Tile tile{r.rows().begin(), r.rows().end(), r.cols().begin(), r.cols().end()};
    kernel.run(in, tile, buffers, per_thread.local());
  };
  switch (parallel.partitioner) {
    case Partitioner::automatic:
      tbb::parallel_for(range, body, tbb::auto_partitioner());
      break;
    case Partitioner::simple:
      tbb::parallel_for(range, body, tbb::simple_partitioner());
      break;
    case Partitioner::fixed:
      tbb::parallel_for(range, body, tbb::static_partitioner());
      break;
  }
  counters = {};
  for (const Counters& c : per_thread) counters += c;
}

std::shared_ptr<const void> prepare_kernel(const KernelInfo& kernel, const Volume& volume,
                                           const View& view, const RenderParams& params) {
  return kernel.prepare ? kernel.prepare(volume, view, params) : nullptr;
}

std::shared_ptr<const void> PreparedCache::get(const KernelInfo& kernel, const Volume& volume,
                                               const View& view, const RenderParams& params) {
  const bool same = prepared_ != nullptr && kernel_ == &kernel && volume_ == &volume &&
                    voxels_ == volume.raw_bytes();
  reused_ =
      same && kernel.serves != nullptr && kernel.serves(prepared_.get(), volume, view, params);
  derived_ = false;
  if (reused_) return prepared_;
  std::shared_ptr<const void> next;
  if (same && kernel.prepare_from != nullptr) {
    next = kernel.prepare_from(prepared_.get(), volume, view, params);
    derived_ = next != nullptr;
  }
  prepared_.reset();  // before preparing: never two copies of a large layout at once
  prepared_ = derived_ ? std::move(next) : prepare_kernel(kernel, volume, view, params);
  kernel_ = &kernel;
  volume_ = &volume;
  voxels_ = volume.raw_bytes();
  return prepared_;
}

void PreparedCache::clear() {
  prepared_.reset();
  kernel_ = nullptr;
  volume_ = nullptr;
  voxels_ = nullptr;
  reused_ = false;
  derived_ = false;
}

}  // namespace drc
