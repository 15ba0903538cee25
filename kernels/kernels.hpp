// One declaration per kernel file; kernels/registry.cpp lists them.
#pragma once
#include "harness/core/kernel.hpp"

namespace drc {

KernelInfo fr_ray_kernel();     // kernels/fr_ray.cpp
KernelInfo full_scan_kernel();  // kernels/full_scan.cpp
KernelInfo dda_kernel();        // kernels/dda.cpp (float)
KernelInfo dda_f64_kernel();    // kernels/dda.cpp (double)
KernelInfo raymarch_kernel();   // kernels/raymarch.cpp
KernelInfo fr_slice_kernel();   // kernels/fr_slice.cpp
#ifdef DRC_HAVE_VOLPACK
KernelInfo volpack_kernel();  // kernels/volpack.cpp (the peer; built when libvolpack is found)
#endif

}  // namespace drc
