// Where a frame's volume comes from: a built-in scene generated in code, or a raw file.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "harness/scene.hpp"
#include "harness/volume.hpp"

namespace drc {

struct VolumeSource {
  std::string scene;        // built-in scene name, or empty
  std::string file;         // raw file path, or empty
  Dims dims{0, 0, 0};       // scene dims, or raw dims (0: from the file name)
  std::optional<DType> dtype;  // raw only; from the file name when absent
  std::uint64_t seed = 1;
  std::uint64_t max_bytes = Volume::kDefaultMaxBytes;
  std::string describe() const;
};

struct LoadedVolume {
  Volume volume;
  std::optional<Scene> scene;  // analytic form of a built-in scene
};

/// Throws std::invalid_argument / std::runtime_error with one readable line on any bad input.
LoadedVolume load_volume(const VolumeSource& source);

/// Parses "N" (cube) or "X,Y,Z" (also "XxYxZ"); throws std::invalid_argument otherwise.
Dims parse_dims(const std::string& s);
/// Parses "DX,DY,DZ" (integers).
IVec3 parse_direction(const std::string& s);

}  // namespace drc
