// The final screen (fr-lines.md §5): a plane perpendicular to the view direction, orthonormal axes
// e1 (columns, to the right) and e2 (rows, downward) oriented by an up vector, square pixels of a
// given pitch in voxel units, centred on the volume's centre and placed on the near plane of the
// volume's bounding sphere, so a real ray from a pixel centre along u starts outside the volume.
#pragma once
#include "harness/core/view.hpp"

namespace drc {

struct Screen {
  int width = 0, height = 0;
  double pitch = 1.0;
  Vec3 u{}, e1{}, e2{};
  Vec3 origin{};  // centre of pixel (0, 0), original frame

  Vec3 pixel_center(double px, double py) const {
    return {origin[0] + px * pitch * e1[0] + py * pitch * e2[0],
            origin[1] + px * pitch * e1[1] + py * pitch * e2[1],
            origin[2] + px * pitch * e1[2] + py * pitch * e2[2]};
  }
};

/// width 0 picks one pixel per voxel across the volume's diagonal. The up vector defaults to +z
/// (to +y when the view is along z). Throws std::invalid_argument for width < 0 or a zero up.
Screen make_screen(const View& view, int width = 0, Vec3 up = {0, 0, 0});

}  // namespace drc
