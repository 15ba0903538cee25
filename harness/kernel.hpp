// The kernel interface: a kernel is a pure computation
//   (volume, view, screen, parameters, a tile of its index space) -> its part of the frame + counters.
// Threading, partitioning, timing, verification and I/O belong to the harness (render.hpp).
// A kernel picks its typed, templated inner loop once per tile; there is no virtual call per voxel.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "harness/frame.hpp"
#include "harness/screen.hpp"
#include "harness/view.hpp"
#include "harness/volume.hpp"

namespace drc {

/// Which grid a kernel's tiles index: FR rays (k1, k2), or pixels (x, y) of the final screen.
enum class IndexSpace { rays, pixels };

struct RenderParams {
  double threshold = 1.0;         // a voxel is "object" iff value >= threshold
  bool early_termination = true;  // stop each ray at its first hit; off = "visit all"
  double step = 0.5;              // raymarch step h in voxel units
  bool refine = true;             // raymarch: refine the iso-crossing by bisection
};

/// Per-voxel visit counts for --verify only: the timed path never touches it.
class VisitCounts {
 public:
  explicit VisitCounts(std::uint64_t voxels) : counts_(voxels, 0) {}
  void add(std::size_t i) {
    std::atomic_ref<std::uint16_t> c(counts_[i]);
    std::uint16_t v = c.load(std::memory_order_relaxed);
    while (v != UINT16_MAX && !c.compare_exchange_weak(v, v + 1, std::memory_order_relaxed)) {
    }
  }
  std::uint16_t operator[](std::size_t i) const { return counts_[i]; }
  std::size_t size() const { return counts_.size(); }

 private:
  std::vector<std::uint16_t> counts_;
};

struct KernelInput {
  const Volume& volume;
  const View& view;
  const Screen& screen;
  const RenderParams& params;
  /// What the kernel's `prepare` built for this volume (a re-laid-out copy, a min-max grid...),
  /// or null for kernels without one. The harness times preparation apart from frames.
  const void* prepared = nullptr;
};

/// Where a kernel writes. Ray-space kernels fill `rays`; pixel-space kernels fill `screen`
/// (hit, depth, value, and normal when the kernel computes its own). `visits` is null except in
/// --verify runs.
struct FrameBuffers {
  RayImage* rays = nullptr;
  ScreenImage* screen = nullptr;
  VisitCounts* visits = nullptr;
};

/// Half-open tile of the index space: rows [r0, r1) (k1, or pixel y), cols [c0, c1) (k2, or x).
struct Tile {
  std::int64_t r0, r1, c0, c1;
};

using KernelFn = void (*)(const KernelInput&, const Tile&, FrameBuffers&, Counters&);
/// Optional, per-pixel kernels: replays one real ray (origin, direction, original frame) through
/// the kernel's own per-ray code and records every step for the pixel verifier
/// (harness/pixel_verify.hpp defines RayTrace). Never called on the timed path.
struct RayTrace;
using TraceFn = void (*)(const KernelInput&, const Vec3& origin, const Vec3& direction,
                         RayTrace& trace);
/// Optional per-volume (and per-view, per-parameter) preparation, run once before frames and
/// timed apart. Returns an opaque object the harness passes back as KernelInput::prepared.
using PrepareFn = std::shared_ptr<const void> (*)(const Volume&, const View&, const RenderParams&);

struct KernelInfo {
  std::string name;
  std::string summary;
  std::string source;       // paper or spec section it implements
  bool integer_only;        // no floating point in the traversal
  bool exactly_once;        // in visit-all mode every voxel is tested exactly once
  IndexSpace space;
  bool computes_normals;    // fills ScreenImage::normal itself
  KernelFn run;
  PrepareFn prepare = nullptr;
  TraceFn trace = nullptr;  // per-pixel kernels: step-by-step replay of one ray (pixel_verify)
  /// False for kernels that visit every voxel whatever params.early_termination says
  /// (full_scan): the FR verifier then holds them to the visit-all contract in both modes.
  bool honours_early_termination = true;
};

/// The one table of kernels (kernels/registry.cpp).
const std::vector<KernelInfo>& kernel_table();
/// Throws std::invalid_argument naming the known kernels for an unknown name.
const KernelInfo& find_kernel(const std::string& name);

}  // namespace drc
