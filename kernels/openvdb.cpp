// openvdb — the second peer: OpenVDB's hierarchical DDA (Debian's libopenvdb, linked
// dynamically), one real ray per screen pixel to the first voxel >= threshold.
//
// Computes: the screen of harness/core/screen.hpp (same pixels, same parallel rays along the view's
//   unit direction u as dda). prepare builds an OpenVDB BoolGrid whose active voxels are the
//   voxels >= threshold (the tree's 8^3 leaves filled block by block in parallel, then added to
//   the tree) and an openvdb::tools::VolumeRayIntersector over it. Per pixel the intersector's
//   hierarchical DDA (VolumeHDDA: root children, internal nodes, leaves) marches the ray to the
//   next span of leaves (or active tiles) that hold active voxels; inside each span a voxel DDA
//   (openvdb::math::DDA<Ray, 0>) tests voxel by voxel until the first active one. Depth is the
//   entry distance t into that voxel along u from the pixel centre (View::continuous_depth, as in
//   dda); value is the voxel's value; normals come from finish_screen's screen-depth differences.
// Frames: drc voxel p is the cube [p - 1/2, p + 1/2]^3; OpenVDB's index-space voxel ijk is
//   [ijk, ijk + 1)^3, so the index-space ray starts at the pixel centre + (1/2, 1/2, 1/2).
// Source: K. Museth, "VDB: High-Resolution Sparse Volumes with Dynamic Topology", ACM TOG 2013;
//   K. Museth, "Hierarchical Digital Differential Analyzer for Efficient Ray-Marching in OpenVDB",
//   SIGGRAPH 2014 talk; OpenVDB's tools/RayIntersector.h and math/DDA.h (API only).
// Cost: prepare (timed apart as prepare_s) reads every voxel once and writes one bit per voxel of
//   each non-empty leaf, then the intersector copies the topology; per pixel O(depth of the
//   tree) node steps through empty space, one accessor lookup per voxel inside occupied leaves.
//   Memory access follows the ray through the tree (cached by the accessor).
// Guarantees: none of the FR kernels' (floating point, per pixel, not exactly-once); the hit mask
//   agrees with fr_ray's and dda's (tests/openvdb_test.cpp). visits.total counts the voxels of the
//   volume the voxel DDA tested (node steps of the hierarchy are not voxel tests and not counted);
//   --verify histograms those tests. rays.crossing counts pixels whose ray crosses the volume box.
// Floating point: OpenVDB's rays divide by the direction (1/0 for a zero component) and clip with
//   inf * 0 products; its flags are its business: held (feholdexcept) around each tile and the
//   caller's environment (trap masks included) restored after.
#include <fmt/format.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <openvdb/math/DDA.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/RayIntersector.h>

#include <algorithm>
#include <cfenv>
#include <memory>
#include <mutex>
#include <vector>

#include "harness/core/fp_hold.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

using Grid = openvdb::BoolGrid;
using Leaf = Grid::TreeType::LeafNodeType;
using Ray = openvdb::math::Ray<double>;
using Intersector = openvdb::tools::VolumeRayIntersector<Grid>;
constexpr std::int64_t kLeafDim = Leaf::DIM;  // 8

struct Prepared {
  Grid::Ptr grid;
  std::unique_ptr<Intersector> intersector;  // null when no voxel is >= threshold
};

// The leaf of block (bx, by, bz), or null when none of its voxels is an object.
template <class T>
std::unique_ptr<Leaf> make_leaf(const Volume& volume, const T* voxels,
                                const ThresholdTest<T>& is_object, std::int64_t bx, std::int64_t by,
                                std::int64_t bz) {
  const Dims& n = volume.dims();
  const std::int64_t x0 = bx * kLeafDim, y0 = by * kLeafDim, z0 = bz * kLeafDim;
  const std::int64_t x1 = std::min(n[0], x0 + kLeafDim), y1 = std::min(n[1], y0 + kLeafDim),
                     z1 = std::min(n[2], z0 + kLeafDim);
  std::unique_ptr<Leaf> leaf;
  for (std::int64_t z = z0; z < z1; ++z) {
    for (std::int64_t y = y0; y < y1; ++y) {
      const T* row = voxels + volume.index(0, y, z);
      for (std::int64_t x = x0; x < x1; ++x) {
        if (!is_object(row[x])) continue;
        if (!leaf) {
          leaf = std::make_unique<Leaf>(
              openvdb::Coord(static_cast<openvdb::Int32>(x0), static_cast<openvdb::Int32>(y0),
                             static_cast<openvdb::Int32>(z0)),
              false, false);
        }
        leaf->setValueOn(Leaf::coordToOffset(openvdb::Coord(static_cast<openvdb::Int32>(x),
                                                            static_cast<openvdb::Int32>(y),
                                                            static_cast<openvdb::Int32>(z))),
                         true);
      }
    }
  }
  return leaf;
}

std::shared_ptr<const void> prepare(const Volume& volume, const View& view,
                                    const RenderParams& params) {
  (void)view;
  if (params.projection != Projection::first_hit) {
    throw std::invalid_argument("openvdb: only the first_hit projection");
  }
  const Dims& n = volume.dims();
  for (int a = 0; a < 3; ++a) {
    if (n[a] > (std::int64_t{1} << 30)) {
      throw std::invalid_argument(fmt::format(
          "openvdb: dims {}x{}x{} beyond OpenVDB's 32-bit coordinates", n[0], n[1], n[2]));
    }
  }
  static std::once_flag initialized;
  std::call_once(initialized, [] { openvdb::initialize(); });

  auto p = std::make_shared<Prepared>();
  p->grid = Grid::create(false);
  const std::int64_t bx = (n[0] + kLeafDim - 1) / kLeafDim, by = (n[1] + kLeafDim - 1) / kLeafDim,
                     bz = (n[2] + kLeafDim - 1) / kLeafDim;
  std::vector<std::unique_ptr<Leaf>> leaves(static_cast<std::size_t>(bx * by * bz));
  with_voxels(volume, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    const ThresholdTest<T> is_object(params.threshold);
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, by * bz),
                      [&](const tbb::blocked_range<std::int64_t>& r) {
                        for (std::int64_t yz = r.begin(); yz < r.end(); ++yz) {
                          for (std::int64_t x = 0; x < bx; ++x) {
                            leaves[static_cast<std::size_t>(yz * bx + x)] =
                                make_leaf(volume, voxels, is_object, x, yz % by, yz / by);
                          }
                        }
                      });
  });
  FpHold hold;
  for (auto& leaf : leaves) {
    if (leaf) p->grid->tree().addLeaf(leaf.release());
  }
  if (!p->grid->empty()) p->intersector = std::make_unique<Intersector>(*p->grid);
  return p;
}

template <class T, bool Verify>
void cast_tile(const KernelInput& in, const Prepared& p, const Tile& tile, const T* voxels,
               FrameBuffers& out, Counters& counters) {
  const Dims& n = in.volume.dims();
  const Screen& screen = in.screen;
  ScreenImage& image = *out.screen;
  const Vec3 u = in.view.unit_direction();
  const openvdb::Vec3d dir(u[0], u[1], u[2]);
  const openvdb::math::BBox<openvdb::Vec3d> box(
      openvdb::Vec3d(0.0), openvdb::Vec3d(static_cast<double>(n[0]), static_cast<double>(n[1]),
                                          static_cast<double>(n[2])));
  const bool early = in.params.early_termination;
  std::unique_ptr<Intersector> isect;
  if (p.intersector) isect = std::make_unique<Intersector>(*p.intersector);  // shallow copy
  using BoolTree = Intersector::TreeT;
  std::unique_ptr<openvdb::tree::ValueAccessor<const BoolTree>> acc;
  if (isect) acc = std::make_unique<openvdb::tree::ValueAccessor<const BoolTree>>(isect->tree());
  for (std::int64_t y = tile.r0; y < tile.r1; ++y) {
    for (std::int64_t x = tile.c0; x < tile.c1; ++x) {
      ++counters.rays_rectangle;
      const Vec3 o = screen.pixel_center(static_cast<double>(x), static_cast<double>(y));
      const Ray ray(openvdb::Vec3d(o[0] + 0.5, o[1] + 0.5, o[2] + 0.5), dir);
      double box_t0 = 0, box_t1 = 0;
      if (!ray.intersects(box, box_t0, box_t1) || !(box_t0 < box_t1)) continue;
      ++counters.rays_crossing;
      if (!isect || !isect->setIndexRay(ray)) continue;
      bool hit = false;
      double t0 = 0, t1 = 0;
      while (!(hit && early) && isect->march(t0, t1)) {
        openvdb::math::DDA<Ray, 0> dda(ray, t0, t1);
        do {
          const openvdb::Coord& c = dda.voxel();
          if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= n[0] || c[1] >= n[1] || c[2] >= n[2])
            continue;  // a leaf reaches past the volume's faces: nothing to test there
          ++counters.voxels_tested;
          const std::size_t index = in.volume.index(c[0], c[1], c[2]);
          if constexpr (Verify) out.visits->add(index);
          if (hit || !acc->isValueOn(c)) continue;
          hit = true;
          ++counters.rays_hit;
          const std::size_t i = image.at(static_cast<int>(x), static_cast<int>(y));
          image.hit[i] = 1;
          image.depth[i] = static_cast<float>(std::max(dda.time(), 0.0));
          image.value[i] = static_cast<float>(voxels[index]);
          if (early) break;
        } while (dda.step());
      }
    }
  }
}

void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  if (in.prepared == nullptr) throw std::logic_error("openvdb: run without prepare");
  const auto& p = *static_cast<const Prepared*>(in.prepared);
  FpHold hold;
  with_voxels(in.volume, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    if (out.visits != nullptr) {
      cast_tile<T, true>(in, p, tile, voxels, out, counters);
    } else {
      cast_tile<T, false>(in, p, tile, voxels, out, counters);
    }
  });
}

}  // namespace

KernelInfo openvdb_kernel() {
  KernelInfo k{"openvdb",
               "the second peer: OpenVDB's hierarchical DDA (VolumeRayIntersector), one ray per "
               "pixel to the first active voxel",
               "Museth TOG 2013, HDDA SIGGRAPH 2014; libopenvdb (dynamically linked)",
               /*integer_only=*/false,
               /*exactly_once=*/false,
               IndexSpace::pixels,
               /*computes_normals=*/false,
               &run};
  k.prepare = &prepare;
  return k;
}

}  // namespace drc
