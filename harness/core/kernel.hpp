// The kernel interface: a kernel is a pure computation
//   (volume, view, screen, parameters, a tile of its index space) -> its part of the frame +
//   counters.
// Threading, partitioning, timing, verification and I/O belong to the harness (render.hpp).
// A kernel picks its typed, templated inner loop once per tile; there is no virtual call per voxel.
#pragma once
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/screen.hpp"
#include "harness/core/view.hpp"
#include "harness/core/volume.hpp"

namespace drc {

/// Which grid a kernel's tiles index: FR rays (k1, k2), or pixels (x, y) of the final screen.
enum class IndexSpace { rays, pixels };

/// What a ray computes over its voxels (front to back along increasing normalized x).
enum class Projection {
  first_hit,  // the paper's: the first voxel >= threshold (depth, major coordinate, value)
  mip,        // maximum value along the ray, and depth/major coordinate of its first occurrence
  xray,       // sum over the ray's voxels of v * exp(-attenuation * t(q)), t = fr-lines.md §3's
              // continuous depth (w x + a1 y + a2 z) / |d| in the normalized frame (0 at the
              // normalized origin corner); attenuation 0: the plain sum, exact in int64 for
              // integer voxels
  composite,  // front-to-back emission-absorption: C += (1 - A) a c, A += (1 - A) a per voxel,
              // (c, a) = transfer(v); stops once A >= opacity_threshold
};
Projection parse_projection(const std::string& s);  // first_hit|mip|xray|composite
const char* projection_name(Projection p);
/// Bit of a projection in KernelInfo::projections.
constexpr unsigned projection_bit(Projection p) {
  return 1u << static_cast<unsigned>(p);
}
constexpr unsigned kAllProjections = 0xFu;

/// A 1D transfer function: control points sorted by value, linear in between, clamped outside.
struct TransferPoint {
  double value, r, g, b, alpha;
  bool operator==(const TransferPoint&) const = default;
};
struct TransferFunction {
  std::vector<TransferPoint> points;
  /// Colour and opacity of one voxel of value v (per unit step; no opacity correction).
  std::array<double, 4> operator()(double v) const;
  /// Throws std::invalid_argument for an empty, unsorted or out-of-[0,1] table.
  void check() const;
};
/// The default table: transparent below 0.1 * vmax, a ramp to a warm, half-opaque top.
TransferFunction default_transfer_function(double vmax);
/// The projection a scene asks for by default (harness/render/effects.cpp holds the one table).
Projection scene_default_projection(const std::string& scene);
/// "v:r:g:b:a;v:r:g:b:a;..." (the CLI and config string form).
TransferFunction parse_transfer_function(const std::string& s);

struct RenderParams {
  double threshold = 1.0;         // a voxel is "object" iff value >= threshold
  bool early_termination = true;  // stop each ray at its first hit; off = "visit all"
  double step = 0.5;              // raymarch step h in voxel units
  bool refine = true;             // raymarch: refine the iso-crossing by bisection
  Projection projection = Projection::first_hit;
  double attenuation = 0.0;         // xray: mu per voxel unit of t (0 = plain sum)
  TransferFunction transfer;        // composite (empty: default_transfer_function of the volume)
  double opacity_threshold = 0.99;  // composite: early ray termination once A >= this (> 1: never)
  // Empty-space skipping (first_hit; kernels that have it: fr_slice with its prepared layout).
  // Neither changes a bit of the image; skipped voxels are counted in
  // Counters::voxels_proven_empty.
  bool skip_bbox = true;    // clip each slice's window to the occupied box of voxels >= threshold
  bool skip_bricks = true;  // skip bricks of the prepared max grid whose maximum is < threshold
};

/// The skipping switches as the CLI and configs spell them: "none", "bbox", "bricks" or
/// "bbox,bricks" (either order). Throws std::invalid_argument for anything else.
inline void parse_skip(const std::string& s, RenderParams& p) {
  if (s == "none") {
    p.skip_bbox = p.skip_bricks = false;
  } else if (s == "bbox" || s == "bricks" || s == "bbox,bricks" || s == "bricks,bbox") {
    p.skip_bbox = s.find("bbox") != std::string::npos;
    p.skip_bricks = s.find("bricks") != std::string::npos;
  } else {
    throw std::invalid_argument("unknown skip mode '" + s +
                                "': expected none, bbox, bricks or bbox,bricks");
  }
}
inline std::string skip_name(const RenderParams& p) {
  if (p.skip_bbox && p.skip_bricks) return "bbox,bricks";
  if (p.skip_bbox) return "bbox";
  return p.skip_bricks ? "bricks" : "none";
}

/// Per-voxel visit counts for --verify only: the timed path never touches it. `add` counts a
/// test of the voxel; `skip` counts the voxel proven empty without a test (empty-space
/// skipping), kept apart so the verifier checks tested + skipped coverage.
class VisitCounts {
 public:
  explicit VisitCounts(std::uint64_t voxels) : counts_(voxels, 0), skips_(voxels, 0) {}
  void add(std::size_t i) { bump(counts_[i]); }
  void skip(std::size_t i) { bump(skips_[i]); }
  std::uint16_t operator[](std::size_t i) const { return counts_[i]; }
  std::uint16_t skipped(std::size_t i) const { return skips_[i]; }
  std::size_t size() const { return counts_.size(); }

 private:
  static void bump(std::uint16_t& slot) {
    std::atomic_ref<std::uint16_t> c(slot);
    std::uint16_t v = c.load(std::memory_order_relaxed);
    while (v != UINT16_MAX && !c.compare_exchange_weak(v, v + 1, std::memory_order_relaxed)) {
    }
  }
  std::vector<std::uint16_t> counts_;
  std::vector<std::uint16_t> skips_;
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
/// (harness/verify/pixel_verify.hpp defines RayTrace). Never called on the timed path.
struct RayTrace;
using TraceFn = void (*)(const KernelInput&, const Vec3& origin, const Vec3& direction,
                         RayTrace& trace);
/// Optional per-volume (and per-view, per-parameter) preparation, run once before frames and
/// timed apart. Returns an opaque object the harness passes back as KernelInput::prepared.
using PrepareFn = std::shared_ptr<const void> (*)(const Volume&, const View&, const RenderParams&);
/// Optional, with PrepareFn: whether an object `prepare` built for this volume (for an earlier
/// view and params) serves a frame of `view` with `params` as it is, so that a camera moving
/// within the kernel's view class prepares nothing (PreparedCache, harness/render/cast.hpp).
using ServesFn = bool (*)(const void* prepared, const Volume&, const View&, const RenderParams&);
/// Optional, with PrepareFn: builds the object for `view` and `params` from one `prepare` built
/// for this volume that does not serve them, keeping what still holds (fr_bits after a threshold
/// change: the slice copy of the view class, binarized anew). Null when nothing can be kept; the
/// caller then prepares from scratch (PreparedCache).
using PrepareFromFn = std::shared_ptr<const void> (*)(const void* kept, const Volume&, const View&,
                                                      const RenderParams&);

/// Parameters beyond the threshold and early termination that a kernel reads (KernelInfo::reads):
/// records list them only for such kernels, configs refuse an axis no selected kernel reads.
enum KernelParam : unsigned { kReadsStep = 1u << 0, kReadsRefine = 1u << 1, kReadsSkip = 1u << 2 };

struct KernelInfo {
  std::string name;
  std::string summary;
  std::string source;  // paper or spec section it implements
  bool integer_only;   // no floating point in the traversal
  bool exactly_once;   // in visit-all mode every voxel is tested exactly once
  IndexSpace space;
  bool computes_normals;  // fills ScreenImage::normal itself
  KernelFn run;
  PrepareFn prepare = nullptr;
  ServesFn serves = nullptr;  // null: a prepared object serves only the frame it was made for
  PrepareFromFn prepare_from = nullptr;  // null: nothing of a kept object is reused
  TraceFn trace = nullptr;  // per-pixel kernels: step-by-step replay of one ray (pixel_verify)
  /// False for kernels that visit every voxel whatever params.early_termination says
  /// (full_scan): the FR verifier then holds them to the visit-all contract in both modes.
  bool honours_early_termination = true;
  /// Projections the kernel computes (projection_bit mask); others are refused before any work.
  unsigned projections = projection_bit(Projection::first_hit);
  /// True for a kernel that renders its whole index space in one call (an external renderer such
  /// as volpack): cast() hands it one tile, the whole space, on the calling thread.
  bool whole_frame = false;
  /// True for a kernel whose tiles should span every column of its index space (fr_bits: a tile
  /// walks every slice's pieces of its rows, so splitting columns re-walks them per column tile):
  /// cast() splits only the rows (a range larger than `grain` rows is halved).
  bool whole_rows = false;
  /// The dimensions the kernel accepts (max_dim 0: no upper limit); prepare refuses others with
  /// std::invalid_argument. The hard cases hold a kernel only to volumes inside its limits.
  std::int64_t min_dim = 1, max_dim = 0;
  unsigned reads = 0;  // KernelParam bits
  /// The kernel the verifiers compare this one's ray image with: an independent traversal of the
  /// same FR rays (fr_ray's and fr_slice's is full_scan's scan, full_scan's is fr_ray's walk).
  /// Empty for kernels without FR rays. Named here, resolved by reference_kernel().
  std::string reference{};
  /// The sort-last MPI path (harness/dist) implements this kernel's walk brick by brick.
  bool mpi_bricks = false;
};

/// Throws std::invalid_argument naming the kernel and the projection if the kernel cannot serve it
/// (or the projection's parameters are invalid).
void check_kernel_projection(const KernelInfo& kernel, const RenderParams& params);

/// The one table of kernels (kernels/registry.cpp).
const std::vector<KernelInfo>& kernel_table();
/// Throws std::invalid_argument naming the known kernels for an unknown name.
const KernelInfo& find_kernel(const std::string& name);
/// The kernel drc render and MPI rendering use when none is named.
const KernelInfo& default_kernel();
/// kernel.reference resolved (std::invalid_argument if the kernel has none).
const KernelInfo& reference_kernel(const KernelInfo& kernel);
/// The names of the kernels with a KernelParam bit in `reads`, comma-separated.
std::string kernels_reading(unsigned param);

}  // namespace drc
