// The image stages after a cast, chosen per render: how normals are estimated, how the ray image
// is warped onto the screen (fr-lines.md §5, the paper's "geometric correction"), and shading.
// A stage that is not requested does not run; each one is timed apart.
#pragma once
#include <nlohmann/json_fwd.hpp>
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
/// The continuous depth a ray-space (FR) first hit reports on the screen. The hit voxel's centre
/// (the paper's z-buffer) lies on average half an FR step behind the surface the voxel samples:
/// a bias of about |d| / (2 w) voxel (+0.5 along an axis, +0.87 along (1, 1, 1)). `entry` reports
/// where the FR ray's real line (fr-lines.md §5) enters the hit voxel's cube instead.
enum class FrDepth {
  centre,  // continuous depth of the hit voxel's centre
  entry,   // continuous depth of the FR ray's real line where it enters the hit voxel
};
enum class Shading {
  none,     // no shading stage: shade = hit mask (written by the warp); composite keeps its colour
  lambert,  // ambient 0.12 + diffuse 0.88 with a headlight
  grey,     // grey map of the screen value normalized by its maximum (mip, xray)
  phong,    // ambient 0.1 + diffuse 0.7 + Blinn-Phong specular 0.3 (n.h)^32, headlight (h = -u)
};
enum class Projection;  // harness/core/kernel.hpp
struct RenderParams;    // harness/core/kernel.hpp

struct ImageEffects {
  NormalMode normals = NormalMode::zbuffer_forward;
  Warp warp = Warp::nearest;
  Shading shading = Shading::lambert;
  FrDepth fr_depth = FrDepth::centre;
};

/// Which image stages ran in one frame and the seconds of each pass (0 for a stage that did not
/// run; the *_ran flags say which ran, so a record lists only those, and tests and benchmarks count
/// stages from them). `shade_fused`: shading ran inside the pass before it (the warp of a
/// first-hit ray image, or the normals of a pixel-space kernel), whose seconds include it.
struct StageTimes {
  double normals_s = 0, warp_s = 0, shade_s = 0;
  bool normals_ran = false, warp_ran = false, shade_ran = false;
  bool shade_fused = false;
};

NormalMode parse_normal_mode(const std::string& s);  // none|forward|central|gradient
Warp parse_warp(const std::string& s);               // nearest|bilinear
Shading parse_shading(const std::string& s);         // none|lambert|grey|phong
FrDepth parse_fr_depth(const std::string& s);        // centre|entry
const char* normal_mode_name(NormalMode m);
const char* warp_name(Warp w);
const char* shading_name(Shading s);
const char* fr_depth_name(FrDepth d);

/// Throws std::invalid_argument for combinations that cannot work (Lambert without normals).
void check_effects(const ImageEffects& e);
/// Also refuses normals (and so Lambert) for projections without a surface (all but first_hit).
void check_effects(const ImageEffects& e, Projection p);
/// The stages a projection needs by default: first_hit forward normals + Lambert; mip and xray
/// no normals + grey map; composite no normals, no shading (its colour is the image).
ImageEffects default_effects(Projection p);

/// The record of what a frame simulated: the projection (and its parameters) and each stage that
/// ran; a stage that did not run has no entry.
nlohmann::json effects_json(const RenderParams& params, const ImageEffects& e,
                            const StageTimes& ran);
/// Seconds of each pass that ran (no entry for the others): "normals", "warp", "shade", or for a
/// pass with shading fused into it "warp+shade" / "normals+shade".
nlohmann::json stages_json(const StageTimes& t);

}  // namespace drc
