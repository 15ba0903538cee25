// fr_ray — the paper's discrete ray caster, ray by ray.
//
// Computes: for every FR ray (k1, k2) of the tile, its O(1) span inside the volume (fr-lines.md
//   §2, entry = max of the projections' entries), then walks it front to back with the
//   incremental integer walk and records the first voxel >= threshold: discrete depth (§3), its
//   major coordinate and value.
// Source: Salam, Nehlig, Andres, "Discrete Ray-Casting", DGCI 1999, §4.3; fr-lines.md §1–3, §6.
// Guarantees: integer arithmetic only; the rays tile the volume, so in visit-all mode every voxel
//   is tested exactly once (total = n0*n1*n2) and in first-hit mode exactly the voxels in front of
//   and including each hit. Its ray image equals full_scan's bit for bit (§3).
// Cost: O(1) per ray set-up without a division (per-view tables of F1, F2 and their remainders,
//   per-tile column intervals, one y interval per row) + one add/compare pair per axis per voxel
//   step; memory access follows the ray, so it strides through the volume (the slice-order
//   kernel fixes that).
#include <algorithm>
#include <vector>

#include "harness/core/fr_walk.hpp"
#include "harness/core/projection.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

// A tile's ray set-up without a division per ray (View::ray_span and FrWalker's own
// constructor divide six to eight times): the view's WalkTables, kept per thread, and the
// z interval of each of the tile's columns; a row's y interval is computed once per row.
struct RaySetup {
  const WalkTables& tables;
  const XInterval* columns;  // [k2 - c0]
  std::int64_t c0;

  static const WalkTables& tables_for(const View& view) {
    thread_local WalkTables t;
    if (!t.matches(view)) t.build(view);
    return t;
  }
  static const XInterval* columns_for(const WalkTables& t, const Tile& tile) {
    thread_local std::vector<XInterval> cols;
    cols.resize(static_cast<std::size_t>(std::max<std::int64_t>(0, tile.c1 - tile.c0)));
    for (std::int64_t k2 = tile.c0; k2 < tile.c1; ++k2)
      cols[static_cast<std::size_t>(k2 - tile.c0)] = t.column_interval(k2);
    return cols.data();
  }
  RaySetup(const View& view, const Tile& tile)
      : tables(tables_for(view)), columns(columns_for(tables, tile)), c0(tile.c0) {}

  /// ray_span(k1, k2) from row k1's y interval and the column's z interval.
  RaySpan span(const XInterval& row, std::int64_t k2) const {
    return span_of(row, columns[k2 - c0]);
  }
};

template <class T, bool Verify, bool Early>
void cast_tile(const KernelInput& in, const Tile& tile, const T* voxels, FrameBuffers& out,
               Counters& counters) {
  const View& view = in.view;
  const ThresholdTest<T> is_object(in.params.threshold);
  RayImage& image = *out.rays;
  const RaySetup setup(view, tile);
  // Counted in registers and added once: the image stores could alias the counters.
  std::uint64_t rectangle = 0, crossing = 0, tested = 0, hits = 0;
  for (std::int64_t k1 = tile.r0; k1 < tile.r1; ++k1) {
    const XInterval row = setup.tables.row_interval(k1);
    for (std::int64_t k2 = tile.c0; k2 < tile.c1; ++k2) {
      ++rectangle;
      const RaySpan span = setup.span(row, k2);
      if (span.empty()) continue;
      ++crossing;
      FrWalker walk(setup.tables, k1, k2, span.entry);
      std::int64_t steps = 0;
      bool hit = false;
      const std::size_t slot = image.at(k1, k2);
      for (;;) {
        ++steps;
        if constexpr (Verify) out.visits->add(static_cast<std::size_t>(walk.index));
        const T v = voxels[walk.index];
        if (!hit && is_object(v)) {
          hit = true;
          image.depth[slot] = static_cast<std::int32_t>(walk.depth(view.c()));
          image.hit_x[slot] = static_cast<std::int32_t>(walk.x);
          image.value[slot] = static_cast<float>(v);
          if constexpr (Early) break;
        }
        if (walk.x == span.exit) break;
        walk.step();
      }
      tested += static_cast<std::uint64_t>(steps);
      hits += hit ? 1 : 0;
    }
  }
  counters.rays_rectangle += rectangle;
  counters.rays_crossing += crossing;
  counters.voxels_tested += tested;
  counters.rays_hit += hits;
}

// The other projections over the same rays and walk: Acc accumulates the ray's voxels front to
// back; only composite may stop early (its opacity threshold), mip and xray see every voxel.
template <class T, class Acc, bool Verify>
void project_tile(const KernelInput& in, const Tile& tile, const T* voxels, FrameBuffers& out,
                  Counters& counters) {
  const View& view = in.view;
  const ProjectionSetup setup(view, in.params);
  RayImage& image = *out.rays;
  const std::int64_t w = view.w(), a1 = view.a1(), a2 = view.a2(), c = view.c();
  const RaySetup rays(view, tile);
  for (std::int64_t k1 = tile.r0; k1 < tile.r1; ++k1) {
    const XInterval row = rays.tables.row_interval(k1);
    for (std::int64_t k2 = tile.c0; k2 < tile.c1; ++k2) {
      ++counters.rays_rectangle;
      const RaySpan span = rays.span(row, k2);
      if (span.empty()) continue;
      ++counters.rays_crossing;
      FrWalker walk(rays.tables, k1, k2, span.entry);
      std::int64_t numerator = w * walk.x + a1 * walk.y + a2 * walk.z + c;
      Acc acc{};
      std::int64_t steps = 0;
      for (;;) {
        ++steps;
        if constexpr (Verify) out.visits->add(static_cast<std::size_t>(walk.index));
        if (acc.add(voxels[walk.index], numerator, walk.x, setup)) break;
        if (walk.x == span.exit) break;
        const std::int64_t y = walk.y, z = walk.z;
        walk.step();
        numerator += w + a1 * (walk.y - y) + a2 * (walk.z - z);
      }
      acc.store(image, image.at(k1, k2), setup);
      counters.voxels_tested += static_cast<std::uint64_t>(steps);
      counters.rays_hit += acc.hit() ? 1 : 0;
    }
  }
}

void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  with_voxels(in.volume, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    if (in.params.projection != Projection::first_hit) {
      with_projection<T>(in.params, [&](auto acc) {
        using Acc = decltype(acc);
        if (out.visits != nullptr) {
          project_tile<T, Acc, true>(in, tile, voxels, out, counters);
        } else {
          project_tile<T, Acc, false>(in, tile, voxels, out, counters);
        }
      });
      return;
    }
    const bool early = in.params.early_termination;
    if (out.visits != nullptr) {
      if (early)
        cast_tile<T, true, true>(in, tile, voxels, out, counters);
      else
        cast_tile<T, true, false>(in, tile, voxels, out, counters);
    } else {
      if (early)
        cast_tile<T, false, true>(in, tile, voxels, out, counters);
      else
        cast_tile<T, false, false>(in, tile, voxels, out, counters);
    }
  });
}

}  // namespace

KernelInfo fr_ray_kernel() {
  KernelInfo k{"fr_ray",
               "discrete FR rays cast one by one, front to back, integer adds only",
               "Salam-Nehlig-Andres 1999 s4.3; fr-lines.md s1-3",
               /*integer_only=*/true,
               /*exactly_once=*/true,
               IndexSpace::rays,
               /*computes_normals=*/false,
               &run};
  k.projections = kAllProjections;
  k.reference = "full_scan";
  k.mpi_bricks = true;  // harness/dist casts these rays through each rank's slab
  return k;
}

}  // namespace drc
