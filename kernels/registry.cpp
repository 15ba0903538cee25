// The one table that maps kernel names to their entry points and metadata. Each kernel lives in
// its own file in kernels/ and exports one KernelInfo; add a line here to register it.
#include <fmt/format.h>

#include <stdexcept>

#include "harness/core/kernel.hpp"
#include "kernels/kernels.hpp"

namespace drc {

const std::vector<KernelInfo>& kernel_table() {
  static const std::vector<KernelInfo> table = {
      fr_ray_kernel(),   full_scan_kernel(), dda_kernel(),     dda_f64_kernel(),
      raymarch_kernel(), fr_slice_kernel(),  fr_bits_kernel(), full_scan_scalar_kernel(),
#ifdef DRC_HAVE_VOLPACK
      volpack_kernel(),
#endif
#ifdef DRC_HAVE_OPENVDB
      openvdb_kernel(),
#endif
  };
  return table;
}

const KernelInfo& find_kernel(const std::string& name) {
  for (const KernelInfo& k : kernel_table()) {
    if (k.name == name) return k;
  }
  std::string known;
  for (const KernelInfo& k : kernel_table()) known += (known.empty() ? "" : ", ") + k.name;
  throw std::invalid_argument(
      fmt::format("unknown kernel '{}': known kernels are {}", name, known));
}

const KernelInfo& default_kernel() {
  return find_kernel("fr_ray");
}

const KernelInfo& reference_kernel(const KernelInfo& kernel) {
  if (kernel.reference.empty())
    throw std::invalid_argument(fmt::format("kernel {} has no reference kernel", kernel.name));
  return find_kernel(kernel.reference);
}

std::string kernels_reading(unsigned param) {
  std::string names;
  for (const KernelInfo& k : kernel_table())
    if (k.reads & param) names += (names.empty() ? "" : ", ") + k.name;
  return names;
}

}  // namespace drc
