// Software prefetch of a byte range, for kernels whose reads jump where the hardware prefetchers do
// not follow (one slice's arrays to the next one's, short runs of a wide slice).
//
// Each line's prefetch is followed by an empty volatile asm that takes its address. It emits
// nothing, but it is a side effect the compiler must keep. GCC 12 at -O2/-O3 takes a function that
// does nothing but __builtin_prefetch for one without side effects, and when it does not inline
// such a function it deletes the calls to it. fr_bits' prefetch of a slice's three arrays (a
// function of three such loops) was compiled to nothing that way until 2d88e79; with it back,
// fr_bits' cast took 0.88-0.94x the time at 512^3. tests/cli/prefetch_codegen.py (ctest
// prefetch_codegen) checks the drc binary's object code for the loops.
#pragma once
#include <cstddef>
#include <cstdint>

namespace drc {

/// Prefetches (into L1) the cache lines of bytes [begin, begin + bytes). A hint: the addresses are
/// formed as integers and never dereferenced, so a range past an array is harmless.
inline void prefetch_lines(std::uintptr_t begin, std::size_t bytes) {
  const std::uintptr_t end = begin + bytes;
  for (std::uintptr_t a = begin & ~std::uintptr_t{63}; a < end; a += 64) {
    __builtin_prefetch(reinterpret_cast<const void*>(a));
    asm volatile("" : : "r"(a));  // kept: see above
  }
}
inline void prefetch_lines(const void* begin, std::size_t bytes) {
  prefetch_lines(reinterpret_cast<std::uintptr_t>(begin), bytes);
}

}  // namespace drc
