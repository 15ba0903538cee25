#include "harness/volume_source.hpp"

#include <charconv>
#include <fmt/format.h>
#include <stdexcept>
#include <vector>

namespace drc {

namespace {

std::vector<std::int64_t> parse_ints(const std::string& s, const char* what) {
  std::vector<std::int64_t> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    std::size_t end = s.find_first_of(",x", pos);
    if (end == std::string::npos) end = s.size();
    const std::string tok = s.substr(pos, end - pos);
    std::int64_t v = 0;
    const char* first = tok.data();
    const char* last = tok.data() + tok.size();
    if (!tok.empty() && *first == '+') ++first;
    auto [ptr, ec] = std::from_chars(first, last, v);
    if (tok.empty() || ec != std::errc() || ptr != last) {
      throw std::invalid_argument(fmt::format("bad {} '{}': expected integers separated by commas",
                                              what, s));
    }
    out.push_back(v);
    pos = end + 1;
  }
  return out;
}

}  // namespace

Dims parse_dims(const std::string& s) {
  const auto v = parse_ints(s, "dims");
  Dims d{};
  if (v.size() == 1) {
    d = {v[0], v[0], v[0]};
  } else if (v.size() == 3) {
    d = {v[0], v[1], v[2]};
  } else {
    throw std::invalid_argument(fmt::format("bad dims '{}': give N or X,Y,Z", s));
  }
  for (auto x : d) {
    if (x <= 0) throw std::invalid_argument(fmt::format("bad dims '{}': must be positive", s));
  }
  return d;
}

IVec3 parse_direction(const std::string& s) {
  if (s.find('x') != std::string::npos) {
    throw std::invalid_argument(fmt::format("bad direction '{}': expected DX,DY,DZ", s));
  }
  const auto v = parse_ints(s, "direction");
  if (v.size() != 3) throw std::invalid_argument(fmt::format("bad direction '{}': expected DX,DY,DZ", s));
  return {v[0], v[1], v[2]};
}

std::string VolumeSource::describe() const {
  if (!scene.empty()) return fmt::format("scene {} {}x{}x{} seed {}", scene, dims[0], dims[1], dims[2], seed);
  return fmt::format("raw {}", file);
}

LoadedVolume load_volume(const VolumeSource& source) {
  if (source.scene.empty() == source.file.empty()) {
    throw std::invalid_argument("give exactly one of a scene (--scene) or a volume file (--volume)");
  }
  LoadedVolume out;
  if (!source.scene.empty()) {
    if (source.dims[0] <= 0) throw std::invalid_argument("a scene needs positive dims (--dims)");
    const std::uint64_t bytes = static_cast<std::uint64_t>(source.dims[0]) *
                                static_cast<std::uint64_t>(source.dims[1]) *
                                static_cast<std::uint64_t>(source.dims[2]);
    if (bytes > source.max_bytes) {
      throw std::invalid_argument(fmt::format("scene dims {}x{}x{} exceed the memory limit",
                                              source.dims[0], source.dims[1], source.dims[2]));
    }
    out.scene = make_scene(source.scene, source.dims, source.seed);
    out.volume = voxelize(*out.scene, source.dims);
    return out;
  }
  Dims dims = source.dims;
  std::optional<DType> dtype = source.dtype;
  const RawSpec spec = parse_raw_name(source.file);
  if (dims[0] == 0) {
    if (!spec.found) {
      throw std::invalid_argument(fmt::format(
          "cannot tell the dims of '{}': pass --dims X,Y,Z and --dtype, or name it like "
          "name_256x256x128_uint8.raw",
          source.file));
    }
    dims = spec.dims;
  }
  if (!dtype) dtype = spec.found ? spec.dtype : DType::u8;
  out.volume = load_raw(source.file, dims, *dtype, source.max_bytes);
  return out;
}

}  // namespace drc
