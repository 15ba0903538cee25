#include "harness/core/limits.hpp"

#include <fmt/format.h>

namespace drc {

namespace {
double gib(std::uint64_t bytes) {
  return static_cast<double>(bytes) / 1073741824.0;
}
}  // namespace

std::optional<std::uint64_t> checked_product(std::initializer_list<std::uint64_t> factors) {
  std::uint64_t p = 1;
  for (std::uint64_t f : factors) {
    if (__builtin_mul_overflow(p, f, &p) || p > (std::uint64_t{1} << 63)) return std::nullopt;
  }
  return p;
}

std::uint64_t check_budget(const Dims& dims, std::uint64_t bytes_per_voxel, std::uint64_t max_bytes,
                           const std::string& what) {
  for (auto d : dims) {
    if (d <= 0) {
      throw LoadError(
          fmt::format("{}: dims must be positive, got {}x{}x{}", what, dims[0], dims[1], dims[2]));
    }
  }
  const auto bytes =
      checked_product({static_cast<std::uint64_t>(dims[0]), static_cast<std::uint64_t>(dims[1]),
                       static_cast<std::uint64_t>(dims[2]), bytes_per_voxel});
  if (!bytes || *bytes > max_bytes) {
    throw LoadError(fmt::format(
        "{}: {}x{}x{} voxels need {} GiB, over the memory limit of {:.3g} "
        "GiB (--max-memory)",
        what, dims[0], dims[1], dims[2],
        bytes ? fmt::format("{:.3g}", gib(*bytes)) : std::string("> 2^33"), gib(max_bytes)));
  }
  return static_cast<std::uint64_t>(dims[0]) * static_cast<std::uint64_t>(dims[1]) *
         static_cast<std::uint64_t>(dims[2]);
}

}  // namespace drc
