// Named view presets and direction helpers shared by the CLI and configs.
#pragma once
#include <string>
#include <vector>

#include "harness/core/view.hpp"

namespace drc {

inline constexpr std::int64_t kDefaultPrecision = 1024;  // S of fr-lines.md §1

struct NamedView {
  std::string label;
  IVec3 direction;
};

/// `paper12`: twelve views spread evenly over the sphere (a Fibonacci spiral; the paper's Fig. 3
/// and 4 show twelve views), quantized with precision S.
std::vector<NamedView> paper12_views(std::int64_t precision = kDefaultPrecision);

/// Views of a named preset; throws std::invalid_argument naming the known presets.
std::vector<NamedView> preset_views(const std::string& name, std::int64_t precision);

}  // namespace drc
