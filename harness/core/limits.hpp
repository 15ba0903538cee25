// Memory limits every volume maker checks before it allocates: an overflow-checked size product,
// the budget check that names what was refused, and the error both loaders and generators throw.
#pragma once
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>

#include "harness/core/volume.hpp"

namespace drc {

/// A refused input: one readable line naming the file and what is wrong with it.
class LoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// a * b * ..., or nullopt when the product passes 2^63 (so callers compare against budgets
/// safely).
std::optional<std::uint64_t> checked_product(std::initializer_list<std::uint64_t> factors);

/// Checks dims are positive and that the volume (and `bytes_per_voxel` of it in any buffer)
/// fits max_bytes; throws LoadError naming `what` otherwise. Returns the voxel count.
std::uint64_t check_budget(const Dims& dims, std::uint64_t bytes_per_voxel, std::uint64_t max_bytes,
                           const std::string& what);

}  // namespace drc
