// The "voxel >= threshold" test 64 voxels at a time, as a compare in the voxel type itself (what a
// SIMD compare needs): bit l of the result is set iff v[l] >= t. Integer thresholds are clamped
// into the type's range (`possible` is 0 when no value of the type reaches them); float compares
// are ordered, so a NaN voxel is never object. Exactly ThresholdTest<T> (harness/core/volume.hpp),
// lane by lane. AVX-512 BW, AVX2 and a portable scalar path give the same bits.
#pragma once
#include <algorithm>
#include <cstdint>
#include <limits>
#include <type_traits>
#if defined(__AVX512BW__) || defined(__AVX2__)
#include <immintrin.h>
#endif

#include "harness/core/volume.hpp"

namespace drc {

template <class T>
struct LaneTest {
  T t{};
  std::uint64_t possible = ~std::uint64_t{0};
  explicit LaneTest(double threshold) {
    const ThresholdTest<T> exact(threshold);
    if constexpr (std::is_integral_v<T>) {
      constexpr auto hi = static_cast<std::int64_t>(std::numeric_limits<T>::max());
      if (exact.t > hi) possible = 0;
      t = static_cast<T>(std::clamp<std::int64_t>(exact.t, 0, hi));
    } else {
      t = exact.t;
    }
  }
  bool operator==(const LaneTest&) const = default;
};

/// Bit l set iff v[l] >= t for l < count (count <= 64), scalar.
template <class T>
std::uint64_t object_bits_scalar(const T* v, std::int64_t count, T t) {
  std::uint64_t bits = 0;
  for (std::int64_t l = 0; l < count; ++l) bits |= std::uint64_t{v[l] >= t} << l;
  return bits;
}

/// Bit l set iff v[l] >= t, for the 64 consecutive elements at v (all of them readable).
#if defined(__AVX512BW__)
inline std::uint64_t object_bits64(const std::uint8_t* v, std::uint8_t t) {
  return _mm512_cmpge_epu8_mask(_mm512_loadu_si512(v), _mm512_set1_epi8(static_cast<char>(t)));
}
inline std::uint64_t object_bits64(const std::uint16_t* v, std::uint16_t t) {
  const __m512i tv = _mm512_set1_epi16(static_cast<short>(t));
  const std::uint64_t lo = _mm512_cmpge_epu16_mask(_mm512_loadu_si512(v), tv);
  const std::uint64_t hi = _mm512_cmpge_epu16_mask(_mm512_loadu_si512(v + 32), tv);
  return lo | hi << 32;
}
inline std::uint64_t object_bits64(const float* v, float t) {
  const __m512 tv = _mm512_set1_ps(t);
  std::uint64_t bits = 0;
  for (int k = 0; k < 4; ++k) {
    const std::uint64_t m = _mm512_cmp_ps_mask(_mm512_loadu_ps(v + 16 * k), tv, _CMP_GE_OQ);
    bits |= m << (16 * k);
  }
  return bits;
}
#elif defined(__AVX2__)
inline std::uint64_t object_bits64(const std::uint8_t* v, std::uint8_t t) {
  const __m256i tv = _mm256_set1_epi8(static_cast<char>(t));
  std::uint64_t bits = 0;
  for (int k = 0; k < 2; ++k) {
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + 32 * k));
    const __m256i ge = _mm256_cmpeq_epi8(_mm256_max_epu8(a, tv), a);
    bits |= std::uint64_t{static_cast<std::uint32_t>(_mm256_movemask_epi8(ge))} << (32 * k);
  }
  return bits;
}
inline std::uint64_t object_bits64(const std::uint16_t* v, std::uint16_t t) {
  const __m256i tv = _mm256_set1_epi16(static_cast<short>(t));
  std::uint64_t bits = 0;
  for (int k = 0; k < 2; ++k) {
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + 32 * k));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + 32 * k + 16));
    const __m256i ga = _mm256_cmpeq_epi16(_mm256_max_epu16(a, tv), a);
    const __m256i gb = _mm256_cmpeq_epi16(_mm256_max_epu16(b, tv), b);
    // packs interleaves the 128-bit halves: a0-7 b0-7 a8-15 b8-15; the permute restores order.
    const __m256i ab = _mm256_permute4x64_epi64(_mm256_packs_epi16(ga, gb), 0xD8);
    bits |= std::uint64_t{static_cast<std::uint32_t>(_mm256_movemask_epi8(ab))} << (32 * k);
  }
  return bits;
}
inline std::uint64_t object_bits64(const float* v, float t) {
  const __m256 tv = _mm256_set1_ps(t);
  std::uint64_t bits = 0;
  for (int k = 0; k < 8; ++k) {
    const int m = _mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(v + 8 * k), tv, _CMP_GE_OQ));
    bits |= std::uint64_t{static_cast<std::uint32_t>(m)} << (8 * k);
  }
  return bits;
}
#else
template <class T>
std::uint64_t object_bits64(const T* v, T t) {
  return object_bits_scalar(v, 64, t);
}
#endif

}  // namespace drc
