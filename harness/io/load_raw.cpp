#include "harness/io/load_raw.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <cstring>
#include <filesystem>

#include "harness/io/atomic_file.hpp"

namespace drc {

Volume parse_raw(ByteSpan bytes, const Dims& dims, DType type, std::uint64_t max_bytes,
                 const std::string& what) {
  check_budget(dims, dtype_size(type), max_bytes, what);
  const std::uint64_t needed = static_cast<std::uint64_t>(dims[0]) *
                               static_cast<std::uint64_t>(dims[1]) *
                               static_cast<std::uint64_t>(dims[2]) * dtype_size(type);
  if (bytes.size() != needed) {
    throw LoadError(fmt::format("{}: {} bytes but {}x{}x{} {} need {}", what, bytes.size(), dims[0],
                                dims[1], dims[2], dtype_name(type), needed));
  }
  Volume v(dims, type, max_bytes);
  if (needed > 0) std::memcpy(v.raw_bytes(), bytes.data(), static_cast<std::size_t>(needed));
  return v;
}

Volume load_raw(const std::string& path, const Dims& dims, DType type, std::uint64_t max_bytes) {
  const InputFile in(path);
  const std::string what = fmt::format("raw '{}'", path);
  check_budget(dims, dtype_size(type), max_bytes, what);
  const std::uint64_t expected = static_cast<std::uint64_t>(dims[0]) *
                                 static_cast<std::uint64_t>(dims[1]) *
                                 static_cast<std::uint64_t>(dims[2]) * dtype_size(type);
  if (expected != in.size()) {
    throw LoadError(fmt::format("volume '{}' has {} bytes but {}x{}x{} {} needs {}", path,
                                in.size(), dims[0], dims[1], dims[2], dtype_name(type), expected));
  }
  Volume v(dims, type, max_bytes);
  if (expected > 0) in.read_at(0, v.raw_bytes(), static_cast<std::size_t>(expected));
  return v;
}

std::string open_scivis_name(const std::string& stem, const Volume& v) {
  const Dims& d = v.dims();
  return fmt::format("{}_{}x{}x{}_{}.raw", stem, d[0], d[1], d[2], dtype_name(v.dtype()));
}

std::string raw_output_path(const std::string& out, const std::string& input_stem,
                            const Volume& v) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(out, ec)) return (fs::path(out) / open_scivis_name(input_stem, v)).string();
  const fs::path p(out);
  const std::string name = p.filename().string();
  if (name.size() < 5 || name.compare(name.size() - 4, 4, ".raw") != 0) {
    throw std::invalid_argument(
        fmt::format("output '{}' must end in .raw (or be a directory)", out));
  }
  const RawSpec spec = parse_raw_name(name);
  if (spec.found) {
    if (spec.dims != v.dims() || spec.dtype != v.dtype()) {
      throw std::invalid_argument(
          fmt::format("output name '{}' says {}x{}x{} {} but the volume is {}x{}x{} {}", name,
                      spec.dims[0], spec.dims[1], spec.dims[2], dtype_name(spec.dtype), v.dims()[0],
                      v.dims()[1], v.dims()[2], dtype_name(v.dtype())));
    }
    return out;
  }
  return (p.parent_path() / open_scivis_name(name.substr(0, name.size() - 4), v)).string();
}

void write_raw_file(const Volume& v, const std::string& path, bool force) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!force && fs::symlink_status(path, ec).type() != fs::file_type::not_found) {
    throw std::invalid_argument(fmt::format("'{}' exists; pass --force to overwrite it", path));
  }
  AtomicFile out(path);
  out.write(v.raw_bytes(), v.byte_size());
  out.commit();
}

}  // namespace drc
