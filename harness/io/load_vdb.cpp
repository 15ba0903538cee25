#include "harness/io/load_vdb.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "harness/io/load_common.hpp"

#ifdef DRC_HAVE_OPENVDB
#include <openvdb/openvdb.h>
#endif

namespace drc {

bool have_openvdb() {
#ifdef DRC_HAVE_OPENVDB
  return true;
#else
  return false;
#endif
}

#ifdef DRC_HAVE_OPENVDB
namespace {

template <class GridT, class Store>
void densify(const GridT& grid, const openvdb::CoordBBox& box, Volume& volume, Store store) {
  const openvdb::Coord lo = box.min();
  const Dims& n = volume.dims();
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox b;
    it.getBoundingBox(b);  // one voxel, or a whole tile
    for (int z = b.min().z(); z <= b.max().z(); ++z)
      for (int y = b.min().y(); y <= b.max().y(); ++y)
        for (int x = b.min().x(); x <= b.max().x(); ++x) {
          const std::int64_t i = x - lo.x(), j = y - lo.y(), k = z - lo.z();
          if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) continue;
          store(static_cast<std::uint64_t>(i + n[0] * (j + n[1] * k)), *it);
        }
  }
}

}  // namespace
#endif

LoadedVolume load_vdb(const std::string& path, const std::string& grid_name,
                      std::uint64_t max_bytes) {
  const std::string what = fmt::format("vdb '{}'", path);
#ifndef DRC_HAVE_OPENVDB
  (void)grid_name;
  (void)max_bytes;
  throw std::invalid_argument(fmt::format(
      "{}: this drc was built without OpenVDB (apt-get install libopenvdb-dev and reconfigure)",
      what));
#else
  openvdb::initialize();
  openvdb::GridPtrVecPtr grids;
  try {
    openvdb::io::File file(path);
    file.open(false);  // no delayed loading: the file is read here, errors surface here
    grids = file.getGrids();
    file.close();
  } catch (const openvdb::Exception& e) {
    throw LoadError(fmt::format("{}: not a readable OpenVDB file ({})", what, e.what()));
  } catch (const std::exception& e) {
    throw LoadError(fmt::format("{}: not a readable OpenVDB file ({})", what, e.what()));
  }
  openvdb::GridBase::Ptr chosen;
  std::string names;
  for (const auto& g : *grids) {
    names += (names.empty() ? "" : ", ") + g->getName() + " (" + g->valueType() + ")";
    const bool usable = g->isType<openvdb::FloatGrid>() || g->isType<openvdb::BoolGrid>();
    if (!chosen && usable && (grid_name.empty() || g->getName() == grid_name)) chosen = g;
  }
  if (!chosen) {
    throw LoadError(fmt::format("{}: no {}float or bool grid; the file holds {}", what,
                                grid_name.empty() ? "" : "'" + grid_name + "' ",
                                names.empty() ? "no grids" : names));
  }
  const openvdb::math::Transform& xf = chosen->transform();
  if (!xf.isLinear()) {
    throw LoadError(
        fmt::format("{}: grid '{}' has a non-linear (frustum) transform", what, chosen->getName()));
  }
  const openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
  LoadedVolume out;
  out.format = "vdb";
  for (int a = 0; a < 3; ++a) {
    for (int r = 0; r < 3; ++r) out.axes[a][r] = m(a, r);  // row a: image of index axis a
    out.spacing[a] = std::sqrt(out.axes[a][0] * out.axes[a][0] + out.axes[a][1] * out.axes[a][1] +
                               out.axes[a][2] * out.axes[a][2]);
    out.origin[a] = m(3, a);
  }
  const openvdb::CoordBBox box = chosen->evalActiveVoxelBoundingBox();
  if (box.empty())
    throw LoadError(fmt::format("{}: grid '{}' has no active voxel", what, chosen->getName()));
  const openvdb::Coord d = box.dim();
  const Dims dims{d.x(), d.y(), d.z()};
  const bool is_float = chosen->isType<openvdb::FloatGrid>();
  check_budget(dims, is_float ? 4 : 1, max_bytes, what);
  out.volume = Volume(dims, is_float ? DType::f32 : DType::u8);
  if (is_float) {
    const auto& grid = *openvdb::gridConstPtrCast<openvdb::FloatGrid>(chosen);
    auto* v = static_cast<float*>(out.volume.raw_bytes());
    std::fill(v, v + out.volume.voxel_count(), grid.background());
    densify(grid, box, out.volume, [v](std::uint64_t i, float x) { v[i] = x; });
  } else {
    const auto& grid = *openvdb::gridConstPtrCast<openvdb::BoolGrid>(chosen);
    auto* v = static_cast<std::uint8_t*>(out.volume.raw_bytes());
    std::fill(v, v + out.volume.voxel_count(), grid.background() ? 1 : 0);
    densify(grid, box, out.volume, [v](std::uint64_t i, bool x) { v[i] = x ? 1 : 0; });
  }
  out.notes.push_back(fmt::format("vdb grid '{}' ({}), active box {}x{}x{} from ({},{},{})",
                                  chosen->getName(), chosen->valueType(), dims[0], dims[1], dims[2],
                                  box.min().x(), box.min().y(), box.min().z()));
  return out;
#endif
}

void write_vdb(const std::string& path, const Volume& volume, const Vec3& spacing, bool as_bool,
               const IVec3& offset) {
#ifndef DRC_HAVE_OPENVDB
  (void)volume;
  (void)spacing;
  (void)as_bool;
  (void)offset;
  throw std::invalid_argument(fmt::format("cannot write '{}': built without OpenVDB", path));
#else
  openvdb::initialize();
  const Dims& n = volume.dims();
  openvdb::Mat4d scale = openvdb::Mat4d::identity();
  for (int a = 0; a < 3; ++a) scale(a, a) = spacing[a];
  auto xf = openvdb::math::Transform::createLinearTransform(scale);
  openvdb::GridPtrVec grids;
  auto fill = [&](auto grid, auto convert) {
    auto acc = grid->getAccessor();
    for (std::int64_t z = 0; z < n[2]; ++z)
      for (std::int64_t y = 0; y < n[1]; ++y)
        for (std::int64_t x = 0; x < n[0]; ++x) {
          const double v = volume.value({x, y, z});
          if (v == 0) continue;
          acc.setValue(
              openvdb::Coord(static_cast<int>(x + offset[0]), static_cast<int>(y + offset[1]),
                             static_cast<int>(z + offset[2])),
              convert(v));
        }
    grid->setTransform(xf);
    grid->setName("density");
    grids.push_back(grid);
  };
  if (as_bool) {
    fill(openvdb::BoolGrid::create(false), [](double v) { return v >= 1; });
  } else {
    fill(openvdb::FloatGrid::create(0.0f), [](double v) { return static_cast<float>(v); });
  }
  const std::string tmp = path + ".tmp";
  openvdb::io::File(tmp).write(grids);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot write '{}'", path));
#endif
}

}  // namespace drc
