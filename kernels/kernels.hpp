// One declaration per kernel file; kernels/registry.cpp lists them.
#pragma once
#include "harness/kernel.hpp"

namespace drc {

KernelInfo fr_ray_kernel();     // kernels/fr_ray.cpp
KernelInfo fr_slice_kernel();   // kernels/fr_slice.cpp

}  // namespace drc
