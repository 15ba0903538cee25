// Sampled built-in volumes with parameters (`--scene NAME --dims N --param k=v`), next to the
// analytic scenes of scene.hpp. All are deterministic from their parameters and the seed.
//
//   marschner_lobb  Marschner & Lobb's test signal (Vis '94): f_M = 6, alpha = 0.25 by default,
//                   on [-1,1]^3 sampled at the grid points, float32 in [0,1]; the iso-surface is
//                   at 0.5 (render with --threshold 0.5).
//   shepp_logan     3-D Shepp-Logan head phantom: the ten-ellipsoid table of Kak & Slaney's
//                   2-D phantom extended to 3-D (as in Schabel's phantom3d), Toft's "modified"
//                   contrasts by default; float32 on [-1,1]^3. Each ellipsoid is centred at its
//                   (x0, y0, z0) and rotated about its centre by the z-x-z Euler angles.
//   checkerboard    cubes of `cell` voxels alternating lo / hi (Kim, Wittenbrink & Pang's
//                   data-level comparison sets, TVCG 2001).
//   ramp            a linear ramp lo..hi along x, y, z or the main diagonal (same source).
//   cloud           value-noise fBm thresholded at the quantile that leaves `fill` of the voxels
//                   >= 1: voxels below are 0, the rest 1..255 rising with the noise. uint8.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "harness/core/volume.hpp"

namespace drc {

struct GeneratorParam {
  const char* name;
  const char* fallback;
  const char* help;
};

struct GeneratorInfo {
  const char* name;
  const char* description;
  std::vector<GeneratorParam> params;
};

const std::vector<GeneratorInfo>& generator_table();
const GeneratorInfo* find_generator(const std::string& name);

/// Samples a generator. Throws std::invalid_argument on an unknown name or parameter, a bad
/// value, or a volume (with its working buffers) past max_bytes, checked before allocating.
Volume generate(const std::string& name, const Dims& dims, std::uint64_t seed,
                const std::map<std::string, std::string>& params, std::uint64_t max_bytes);

/// The continuous functions, for tests and accuracy work. Coordinates in [-1,1]^3.
double marschner_lobb(double x, double y, double z, double f_m = 6.0, double alpha = 0.25);
double shepp_logan(double x, double y, double z, bool modified = true);

}  // namespace drc
