// The final screen (fr-lines.md §5): a plane perpendicular to the world direction of travel,
// orthonormal world axes e1 (columns, to the right) and e2 (rows, downward) oriented by an up
// vector, square pixels of a given pitch in world units, centred on the volume's centre (plus a
// pan) and placed on the near plane of the volume's world bounding sphere, so a real ray from a
// pixel centre along the direction starts outside the volume. Projection is parallel: the FR
// rays of one view are parallel lines (one integer direction), so the eye gives a direction only.
//
// origin, e1, e2, pitch and u are world quantities; pixel_center() returns the grid (index-space)
// point kernels march from. With unit spacing both frames coincide bit for bit.
#pragma once
#include <string>

#include "harness/core/view.hpp"

namespace drc {

struct Screen {
  int width = 0, height = 0;
  double pitch = 1.0;     // world units per pixel
  Vec3 u{}, e1{}, e2{};   // world frame
  Vec3 origin{};          // centre of pixel (0, 0), world frame
  Vec3 spacing{1, 1, 1};  // the view's voxel spacing (world = spacing * grid)

  /// World point of a (fractional) pixel position.
  Vec3 world_center(double px, double py) const {
    return {origin[0] + px * pitch * e1[0] + py * pitch * e2[0],
            origin[1] + px * pitch * e1[1] + py * pitch * e2[1],
            origin[2] + px * pitch * e1[2] + py * pitch * e2[2]};
  }
  /// Grid point (index units, original frame) of a pixel position: where kernels start rays.
  Vec3 pixel_center(double px, double py) const {
    const Vec3 p = world_center(px, py);
    return {p[0] / spacing[0], p[1] / spacing[1], p[2] / spacing[2]};
  }
};

/// How the screen frames the volume. Defaults reproduce the historical screen: square, the
/// bounding sphere's diameter across, one pixel per (smallest) voxel.
struct ScreenFrame {
  int width = 0;           // 0: one pixel per smallest spacing across the bounding diameter
  int height = 0;          // 0: = width (square)
  double zoom = 1.0;       // > 1 magnifies: the field of view is the diameter / zoom
  double pan[2] = {0, 0};  // the view centre moves right (e1) and up (-e2), in world units
  double extent = 0;       // > 0: world size of the wider image side before zoom (--fit sets it)
  Vec3 center_offset{0, 0, 0};  // world offset of the point looked at from the volume centre
};

/// A replayable camera: the integer grid direction the FR rays use (not re-quantized on replay),
/// the up vector, the framing and the background of the shaded image. Parallel projection.
struct Camera {
  IVec3 direction{0, 0, 0};
  Vec3 up{0, 0, 0};  // 0: the default (+z, +y along z)
  ScreenFrame frame;
  Vec3 spacing{1, 1, 1};     // the grid spacing it was made for (checked on replay)
  Vec3 background{0, 0, 0};  // colour of missed pixels, each in [0, 1]
  int supersample = 1;       // s x s rays per shown pixel, box filtered
  bool operator==(const Camera&) const;
};

/// The frame that fits the box [lo, hi] (grid coordinates, inclusive voxel centres, widened by
/// half a voxel) on a W x H screen of the view with the given up vector, with a margin
/// (fraction of the size): extent and centre offset set, zoom 1, no pan.
ScreenFrame fit_frame(const View& view, ScreenFrame frame, const Vec3& up, const Vec3& lo,
                      const Vec3& hi, double margin = 0.04);

/// Parses "W" or "WxH" (positive integers); throws std::invalid_argument.
void parse_screen_size(const std::string& s, int& width, int& height);

/// width 0 picks one pixel per voxel across the volume's diagonal. The up vector defaults to +z
/// (to +y when the view is along z). Throws std::invalid_argument for width < 0 or a zero up.
Screen make_screen(const View& view, int width = 0, Vec3 up = {0, 0, 0});
/// The same with the full framing (size W x H, zoom, pan, fitted extent, looked-at point).
Screen make_screen(const View& view, const ScreenFrame& frame, Vec3 up);

}  // namespace drc
