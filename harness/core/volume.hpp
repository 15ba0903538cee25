// A scalar volume: dims (n0, n1, n2), x = axis 0 the fastest in memory, one of three voxel types.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "harness/core/view.hpp"

namespace drc {

enum class DType { u8, u16, f32 };

const char* dtype_name(DType t);
/// Parses "uint8", "uint16", "float32"; throws std::invalid_argument otherwise.
DType parse_dtype(const std::string& s);
std::size_t dtype_size(DType t);

class Volume {
 public:
  Volume() = default;
  /// Zero-filled volume. Throws std::invalid_argument on non-positive dims or a size past
  /// max_bytes (a guard against absurd allocations).
  Volume(const Dims& dims, DType type, std::uint64_t max_bytes = kDefaultMaxBytes);

  static constexpr std::uint64_t kDefaultMaxBytes = std::uint64_t{16} << 30;

  /// A volume over memory it does not own (a numpy array in the Python module): `data` holds
  /// dims[0]*dims[1]*dims[2] voxels of `type`, x fastest, and stays valid while `owner` lives.
  /// Copies share that memory. Nothing is copied, so a kernel reads the caller's array in place.
  static Volume view_of(const Dims& dims, DType type, void* data, std::shared_ptr<void> owner);
  bool is_view() const { return external_ != nullptr; }

  const Dims& dims() const { return dims_; }
  DType dtype() const { return dtype_; }
  std::uint64_t voxel_count() const {
    return static_cast<std::uint64_t>(dims_[0]) * static_cast<std::uint64_t>(dims_[1]) *
           static_cast<std::uint64_t>(dims_[2]);
  }
  std::size_t index(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return static_cast<std::size_t>(x + dims_[0] * (y + dims_[1] * z));
  }
  std::size_t index(const IVec3& p) const { return index(p[0], p[1], p[2]); }

  template <class T>
  T* data() {
    if (external_ != nullptr) {
      const bool match = (std::is_same_v<T, std::uint8_t> && dtype_ == DType::u8) ||
                         (std::is_same_v<T, std::uint16_t> && dtype_ == DType::u16) ||
                         (std::is_same_v<T, float> && dtype_ == DType::f32);
      return match ? static_cast<T*>(external_) : nullptr;
    }
    if constexpr (std::is_same_v<T, std::uint8_t>) return u8_.data();
    if constexpr (std::is_same_v<T, std::uint16_t>) return u16_.data();
    if constexpr (std::is_same_v<T, float>) return f32_.data();
  }
  template <class T>
  const T* data() const {
    return const_cast<Volume*>(this)->data<T>();
  }
  void* raw_bytes();
  const void* raw_bytes() const { return const_cast<Volume*>(this)->raw_bytes(); }
  std::size_t byte_size() const { return voxel_count() * dtype_size(dtype_); }

  double value(std::size_t i) const;
  double value(const IVec3& p) const { return value(index(p)); }
  void set(std::size_t i, double v);  // rounds and clamps for the integer types

  /// Smallest and largest voxel value.
  std::pair<double, double> range() const;
  std::uint64_t count_at_least(double threshold) const;

 private:
  Dims dims_{0, 0, 0};
  DType dtype_ = DType::u8;
  std::vector<std::uint8_t> u8_;
  std::vector<std::uint16_t> u16_;
  std::vector<float> f32_;
  void* external_ = nullptr;              // view_of: the caller's voxels
  std::shared_ptr<void> external_owner_;  // keeps them alive
};

/// Calls f(const T* data) with the volume's voxels typed. Kernels pick their inner loop here,
/// once per call, never per voxel.
template <class F>
decltype(auto) with_voxels(const Volume& v, F&& f) {
  switch (v.dtype()) {
    case DType::u8:
      return f(v.data<std::uint8_t>());
    case DType::u16:
      return f(v.data<std::uint16_t>());
    case DType::f32:
      break;
  }
  return f(v.data<float>());
}

/// The "voxel >= threshold" test in the voxel type: integers compare against ceil(threshold) in
/// int64, floats against the smallest float >= threshold, so the test is exact for every type.
template <class T>
struct ThresholdTest {
  using Cmp = std::conditional_t<std::is_integral_v<T>, std::int64_t, float>;
  Cmp t;
  explicit ThresholdTest(double threshold) {
    if constexpr (std::is_integral_v<T>) {
      const double c = std::ceil(threshold);
      t = c > 1e18 ? std::numeric_limits<std::int64_t>::max()
                   : (c < -1e18 ? std::numeric_limits<std::int64_t>::min()
                                : static_cast<std::int64_t>(c));
    } else {
      float f = static_cast<float>(threshold);
      if (static_cast<double>(f) < threshold)
        f = std::nextafter(f, std::numeric_limits<float>::infinity());
      t = f;
    }
  }
  bool operator()(T v) const { return static_cast<Cmp>(v) >= t; }
};

struct RawSpec {
  Dims dims{0, 0, 0};
  DType dtype = DType::u8;
  bool found = false;
};
/// Dims and type from an Open SciVis style name such as "bonsai_256x256x256_uint8.raw".
RawSpec parse_raw_name(const std::string& path);

}  // namespace drc
