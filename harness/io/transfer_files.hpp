// Transfer functions by name and from files (issue 18): presets on the volume's value range, and
// ParaView-style colour map JSON ("RGBPoints": x r g b ..., optional "Points": x opacity mid
// sharpness ... for opacity), rescaled to the volume's range as ParaView applies presets.
#pragma once
#include <string>
#include <vector>

#include "harness/core/kernel.hpp"

namespace drc {

/// Preset names: grey, bone, skin, viridis, magma, coolwarm.
const std::vector<std::string>& transfer_preset_names();
bool is_transfer_preset(const std::string& name);
/// The preset over [lo, hi]: colour from the map, opacity a ramp (transparent at lo).
TransferFunction transfer_preset(const std::string& name, double lo, double hi);
/// Reads a ParaView colour map JSON (an object or an array of them; the first is used) and maps
/// its RGBPoints' range onto [lo, hi]. Opacity from "Points" when given, else a ramp 0 -> 0.6.
/// Throws std::invalid_argument with one line on bad input.
TransferFunction read_paraview_colormap(const std::string& path, double lo, double hi);

}  // namespace drc
