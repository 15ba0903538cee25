// OpenVDB (.vdb) volumes through Debian's libopenvdb (built when found at configure time, like
// VolPack): one float or bool grid (the first such grid, or `--param grid=NAME`) densified over
// its active voxels' bounding box within the memory budget; inactive voxels get the grid's
// background. Float grids become float32 volumes, bool grids uint8 (1 active-true, 0 else). The
// grid's voxel size is the spacing; a transform that is not an axis-aligned scale and
// translation is refused (oblique), as are non-linear (frustum) transforms.
#pragma once
#include <cstdint>
#include <string>

#include "harness/io/volume_source.hpp"

namespace drc {

bool have_openvdb();
/// Throws std::invalid_argument / LoadError with one line on bad input.
LoadedVolume load_vdb(const std::string& path, const std::string& grid_name,
                      std::uint64_t max_bytes);

/// Writes a volume as one grid named "density" (float, or bool with voxels >= 1 active-true when
/// `as_bool`) with the given voxel size, translated so that index p sits at spacing * (p + offset).
/// Voxels equal to the background (0) stay inactive. For tests and conversions.
void write_vdb(const std::string& path, const Volume& volume, const Vec3& spacing, bool as_bool,
               const IVec3& offset = {0, 0, 0});

}  // namespace drc
