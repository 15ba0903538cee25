// Camera files: a render's camera as JSON (the "camera" block of `drc render --json`, or the file
// of --save-camera), read back by --camera so any image can be replayed bit for bit. Strict: a
// key nothing reads, a wrong type or value is refused with its JSON path.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "harness/core/screen.hpp"

namespace drc {

nlohmann::json camera_json(const Camera& camera);
/// Reads a camera object, or a render record holding one under "camera".
Camera camera_from_json(const nlohmann::json& j);
/// Reads a camera file; throws std::invalid_argument with one readable line.
Camera read_camera_file(const std::string& path);

}  // namespace drc
