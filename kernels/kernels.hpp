// One declaration per kernel file; kernels/registry.cpp lists them.
#pragma once
#include "harness/core/kernel.hpp"

namespace drc {

KernelInfo fr_ray_kernel();            // kernels/fr_ray.cpp
KernelInfo full_scan_kernel();         // kernels/full_scan.cpp
KernelInfo full_scan_scalar_kernel();  // kernels/full_scan_scalar.cpp (the 1999 baseline)
KernelInfo dda_kernel();               // kernels/dda.cpp (float)
KernelInfo dda_f64_kernel();           // kernels/dda.cpp (double)
KernelInfo raymarch_kernel();          // kernels/raymarch.cpp
KernelInfo fr_slice_kernel();          // kernels/fr_slice.cpp
KernelInfo fr_bits_kernel();           // kernels/fr_bits.cpp (AVX-512 where built with it)
/// fr_bits forced onto its portable 64-bit path: not in the registry; tests hold it to the same
/// bits as the vector path.
KernelInfo fr_bits_portable_kernel();
bool fr_bits_simd();  // whether fr_bits_kernel() runs the AVX-512 path in this build
#ifdef DRC_HAVE_VOLPACK
KernelInfo volpack_kernel();  // kernels/volpack.cpp (the peer; built when libvolpack is found)
#endif
#ifdef DRC_HAVE_OPENVDB
KernelInfo openvdb_kernel();  // kernels/openvdb.cpp (second peer; built when libopenvdb is found)
#endif

}  // namespace drc
