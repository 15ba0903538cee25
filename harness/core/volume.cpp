#include "harness/core/volume.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>

namespace drc {

const char* dtype_name(DType t) {
  switch (t) {
    case DType::u8:
      return "uint8";
    case DType::u16:
      return "uint16";
    case DType::f32:
      return "float32";
  }
  return "?";
}

DType parse_dtype(const std::string& s) {
  if (s == "uint8") return DType::u8;
  if (s == "uint16") return DType::u16;
  if (s == "float32") return DType::f32;
  throw std::invalid_argument(
      fmt::format("unknown dtype '{}': expected uint8, uint16 or float32", s));
}

std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::u8:
      return 1;
    case DType::u16:
      return 2;
    case DType::f32:
      return 4;
  }
  return 1;
}

Volume::Volume(const Dims& dims, DType type, std::uint64_t max_bytes) : dims_(dims), dtype_(type) {
  for (int i = 0; i < 3; ++i) {
    if (dims[i] <= 0) {
      throw std::invalid_argument(
          fmt::format("volume dims must be positive, got {}x{}x{}", dims[0], dims[1], dims[2]));
    }
  }
  const unsigned __int128 bytes = static_cast<unsigned __int128>(dims[0]) *
                                  static_cast<unsigned __int128>(dims[1]) *
                                  static_cast<unsigned __int128>(dims[2]) * dtype_size(type);
  if (bytes > max_bytes) {
    throw std::invalid_argument(fmt::format(
        "volume {}x{}x{} {} needs {:.3g} GiB, over the memory limit of {:.3g} GiB", dims[0],
        dims[1], dims[2], dtype_name(type), static_cast<double>(bytes) / (1 << 30),
        static_cast<double>(max_bytes) / (1 << 30)));
  }
  const auto n = static_cast<std::size_t>(voxel_count());
  switch (type) {
    case DType::u8:
      u8_.assign(n, 0);
      break;
    case DType::u16:
      u16_.assign(n, 0);
      break;
    case DType::f32:
      f32_.assign(n, 0.0f);
      break;
  }
}

Volume Volume::view_of(const Dims& dims, DType type, void* data, std::shared_ptr<void> owner) {
  for (auto d : dims) {
    if (d <= 0) throw std::invalid_argument("volume dims must be positive");
  }
  if (data == nullptr) throw std::invalid_argument("volume view of no data");
  Volume v;
  v.dims_ = dims;
  v.dtype_ = type;
  v.external_ = data;
  v.external_owner_ = std::move(owner);
  return v;
}

void* Volume::raw_bytes() {
  if (external_ != nullptr) return external_;
  switch (dtype_) {
    case DType::u8:
      return u8_.data();
    case DType::u16:
      return u16_.data();
    case DType::f32:
      return f32_.data();
  }
  return nullptr;
}

double Volume::value(std::size_t i) const {
  return with_voxels(*this, [&](const auto* d) { return static_cast<double>(d[i]); });
}

void Volume::set(std::size_t i, double v) {
  switch (dtype_) {
    case DType::u8:
      data<std::uint8_t>()[i] = static_cast<std::uint8_t>(std::clamp(std::round(v), 0.0, 255.0));
      break;
    case DType::u16:
      data<std::uint16_t>()[i] =
          static_cast<std::uint16_t>(std::clamp(std::round(v), 0.0, 65535.0));
      break;
    case DType::f32:
      data<float>()[i] = static_cast<float>(v);
      break;
  }
}

std::pair<double, double> Volume::range() const {
  return with_voxels(*this, [&](const auto* d) {
    const auto n = static_cast<std::size_t>(voxel_count());
    if (n == 0) return std::pair<double, double>{0, 0};
    auto [lo, hi] = std::minmax_element(d, d + n);
    return std::pair<double, double>{static_cast<double>(*lo), static_cast<double>(*hi)};
  });
}

std::uint64_t Volume::count_at_least(double threshold) const {
  return with_voxels(*this, [&](const auto* d) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(d)>>;
    const ThresholdTest<T> test(threshold);
    std::uint64_t count = 0;
    const auto n = static_cast<std::size_t>(voxel_count());
    for (std::size_t i = 0; i < n; ++i) count += test(d[i]) ? 1 : 0;
    return count;
  });
}

RawSpec parse_raw_name(const std::string& path) {
  static const std::regex kPattern(R"(_(\d+)x(\d+)x(\d+)_(uint8|uint16|float32)\.raw$)");
  std::smatch m;
  const std::string name = std::filesystem::path(path).filename().string();
  RawSpec spec;
  if (std::regex_search(name, m, kPattern)) {
    try {
      spec.dims = {std::stoll(m[1]), std::stoll(m[2]), std::stoll(m[3])};
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format("dims in file name '{}' are out of range", name));
    }
    spec.dtype = parse_dtype(m[4]);
    spec.found = true;
  }
  return spec;
}

}  // namespace drc
