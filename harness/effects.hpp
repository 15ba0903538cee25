// The image stages after a cast, chosen per render: how normals are estimated, how the ray image
// is warped onto the screen (fr-lines.md §5, the paper's "geometric correction"), and shading.
// A stage that is not requested does not run; each one is timed apart.
#pragma once
#include <string>

namespace drc {

enum class NormalMode {
  none,             // no normals (shading must be none)
  zbuffer_forward,  // forward differences of the z-buffer (the paper's), backward at holes
  zbuffer_central,  // central differences of the z-buffer, one-sided at holes and borders
  gradient,         // central-difference gradient of the volume at the hit voxel
};
enum class Warp {
  nearest,   // nearest ray per screen pixel
  bilinear,  // bilinear over the four surrounding rays; a pixel hits if >= half its weight does
};
enum class Shading {
  none,     // shade = hit mask
  lambert,  // ambient 0.12 + diffuse 0.88 with a headlight
};

struct ImageEffects {
  NormalMode normals = NormalMode::zbuffer_forward;
  Warp warp = Warp::nearest;
  Shading shading = Shading::lambert;
};

/// Seconds spent in each image stage of one frame (0 for a stage that did not run).
struct StageTimes {
  double normals_s = 0, warp_s = 0, shade_s = 0;
};

NormalMode parse_normal_mode(const std::string& s);  // none|forward|central|gradient
Warp parse_warp(const std::string& s);               // nearest|bilinear
Shading parse_shading(const std::string& s);         // none|lambert
const char* normal_mode_name(NormalMode m);
const char* warp_name(Warp w);
const char* shading_name(Shading s);

/// Throws std::invalid_argument for combinations that cannot work (Lambert without normals).
void check_effects(const ImageEffects& e);

}  // namespace drc
