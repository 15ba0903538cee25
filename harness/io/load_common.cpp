#include "harness/io/load_common.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "harness/io/atomic_file.hpp"

namespace drc {

namespace {

double gib(std::uint64_t bytes) {
  return static_cast<double>(bytes) / 1073741824.0;
}

template <class T>
T load_sample(const std::byte* p, bool big_endian) {
  using U = std::conditional_t<
      sizeof(T) == 1, std::uint8_t,
      std::conditional_t<sizeof(T) == 2, std::uint16_t,
                         std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
  U u;
  std::memcpy(&u, p, sizeof(U));
  if constexpr (sizeof(U) > 1) {
    if (big_endian != (std::endian::native == std::endian::big)) {
      if constexpr (sizeof(U) == 2) u = __builtin_bswap16(u);
      if constexpr (sizeof(U) == 4) u = __builtin_bswap32(u);
      if constexpr (sizeof(U) == 8) u = __builtin_bswap64(u);
    }
  }
  return std::bit_cast<T>(u);
}

// double -> float without the undefined behaviour of an out-of-range conversion.
float to_float(double v) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (v > kMax) return std::numeric_limits<float>::infinity();
  if (v < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

struct ValueStats {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  bool all_integral = true;
  bool any_nonfinite = false;
};

template <class T>
ValueStats scan(const std::byte* data, std::size_t n, const SampleLayout& l) {
  ValueStats s;
  const bool scaled = l.slope != 1.0 || l.inter != 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double v = static_cast<double>(load_sample<T>(data + i * sizeof(T), l.big_endian));
    if (scaled) v = l.slope * v + l.inter;
    if (!std::isfinite(v)) {
      s.any_nonfinite = true;
      s.all_integral = false;
      continue;
    }
    s.lo = std::min(s.lo, v);
    s.hi = std::max(s.hi, v);
    if (s.all_integral && v != std::floor(v)) s.all_integral = false;
  }
  return s;
}

template <class T>
void convert(const std::byte* data, std::size_t n, const SampleLayout& l, Volume& out) {
  const bool scaled = l.slope != 1.0 || l.inter != 0.0;
  with_voxels(out, [&](const auto* cdst) {
    using D = std::remove_cv_t<std::remove_pointer_t<decltype(cdst)>>;
    D* dst = const_cast<D*>(cdst);
    for (std::size_t i = 0; i < n; ++i) {
      const T s = load_sample<T>(data + i * sizeof(T), l.big_endian);
      if constexpr (std::is_same_v<T, D>) {
        if (!scaled) {
          dst[i] = s;
          continue;
        }
      }
      double v = static_cast<double>(s);
      if (scaled) v = l.slope * v + l.inter;
      if constexpr (std::is_same_v<D, float>) {
        dst[i] = to_float(v);
      } else {
        dst[i] = static_cast<D>(v);  // integral and in range by the choice of D
      }
    }
    return 0;
  });
}

template <class F>
decltype(auto) with_sample_type(SampleType t, F&& f) {
  switch (t) {
    case SampleType::i8:
      return f(std::int8_t{});
    case SampleType::u8:
      return f(std::uint8_t{});
    case SampleType::i16:
      return f(std::int16_t{});
    case SampleType::u16:
      return f(std::uint16_t{});
    case SampleType::i32:
      return f(std::int32_t{});
    case SampleType::u32:
      return f(std::uint32_t{});
    case SampleType::i64:
      return f(std::int64_t{});
    case SampleType::u64:
      return f(std::uint64_t{});
    case SampleType::f32:
      return f(float{});
    case SampleType::f64:
      break;
  }
  return f(double{});
}

}  // namespace

InputFile::InputFile(const std::string& path, bool is_input) : path_(path) {
  // O_NONBLOCK: opening a FIFO without a writer would otherwise wait forever.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    throw LoadError(fmt::format("cannot open '{}': {}", path, std::strerror(errno)));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int err = errno;
    ::close(fd_);
    throw LoadError(fmt::format("cannot read '{}': {}", path, std::strerror(err)));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd_);
    const char* kind = S_ISDIR(st.st_mode)    ? "a directory"
                       : S_ISFIFO(st.st_mode) ? "a FIFO"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a regular file";
    throw LoadError(
        fmt::format("cannot read '{}': it is {}; drc reads only regular files", path, kind));
  }
  const int flags = ::fcntl(fd_, F_GETFL);
  if (flags >= 0) ::fcntl(fd_, F_SETFL, flags & ~O_NONBLOCK);
  size_ = static_cast<std::uint64_t>(st.st_size);
  if (is_input) register_input(path);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

void InputFile::read_at(std::uint64_t offset, void* dst, std::size_t n) const {
  auto* p = static_cast<char*>(dst);
  while (n > 0) {
    const ssize_t r =
        ::pread(fd_, p, std::min<std::size_t>(n, 1u << 30), static_cast<off_t>(offset));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw LoadError(fmt::format("cannot read '{}': {}", path_, std::strerror(errno)));
    if (r == 0) throw LoadError(fmt::format("cannot read '{}': short read", path_));
    p += r;
    n -= static_cast<std::size_t>(r);
    offset += static_cast<std::uint64_t>(r);
  }
}

Bytes InputFile::head(std::size_t n) const {
  Bytes b(static_cast<std::size_t>(std::min<std::uint64_t>(n, size_)));
  read_at(0, b.data(), b.size());
  return b;
}

Bytes read_file_bytes(const std::string& path, std::uint64_t max_bytes) {
  const InputFile in(path);
  const std::uint64_t size = in.size();
  if (size > max_bytes) {
    throw LoadError(
        max_bytes >= (std::uint64_t{1} << 26)
            ? fmt::format("'{}' has {:.3g} GiB, over the memory limit of {:.3g} GiB", path,
                          gib(size), gib(max_bytes))
            : fmt::format("'{}' has {} bytes, more than the {} allowed (what its header "
                          "declares, within the memory limit)",
                          path, size, max_bytes));
  }
  Bytes bytes(static_cast<std::size_t>(size));
  in.read_at(0, bytes.data(), bytes.size());
  return bytes;
}

std::string read_file_text(const std::string& path, std::uint64_t max_bytes, bool is_input) {
  const InputFile in(path, is_input);
  if (in.size() > max_bytes) {
    throw LoadError(
        fmt::format("'{}' has {} bytes, more than the {} allowed", path, in.size(), max_bytes));
  }
  std::string text(static_cast<std::size_t>(in.size()), '\0');
  in.read_at(0, text.data(), text.size());
  return text;
}

Bytes read_file_head(const std::string& path, std::size_t n) {
  return InputFile(path).head(n);
}

std::string trim_blanks(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

std::string lower_ascii(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string shown(std::string_view s, std::size_t max_chars) {
  std::string out;
  for (char c : s.substr(0, max_chars)) out += (c >= 32 && c < 127) ? c : '?';
  return s.size() > max_chars ? out + "..." : out;
}

std::string companion_path(const std::string& path, const std::string& name) {
  const std::filesystem::path p(name);
  if (p.is_absolute()) return name;
  return (std::filesystem::path(path).parent_path() / p).string();
}

std::uint64_t gzip_size_bound(std::uint64_t inflated) {
  return inflated + inflated / 2048 + 65536;
}

bool is_gzip(ByteSpan b) {
  return b.size() >= 2 && b[0] == std::byte{0x1f} && b[1] == std::byte{0x8b};
}

namespace {

// Inflates a gzip (or zlib) stream, concatenated members included, handing each inflated chunk
// to `sink`; stops with an error once more than `limit` bytes come out. `past_limit` is the
// message for that case.
template <class Sink>
void inflate_into(ByteSpan compressed, std::uint64_t limit, const std::string& past_limit,
                  Sink&& sink) {
  z_stream zs{};
  // 15 + 32: accept gzip and zlib headers alike.
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw LoadError("gzip: cannot initialise zlib");
  std::size_t fed = 0;
  std::uint64_t total = 0;
  std::array<std::byte, 1 << 16> chunk;
  bool finished = false;
  std::string error;
  while (error.empty()) {
    if (zs.avail_in == 0 && fed < compressed.size()) {
      const std::size_t n = std::min<std::size_t>(compressed.size() - fed, 1u << 30);
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data() + fed));
      zs.avail_in = static_cast<uInt>(n);
      fed += n;
    }
    zs.next_out = reinterpret_cast<Bytef*>(chunk.data());
    zs.avail_out = static_cast<uInt>(chunk.size());
    const int rc = inflate(&zs, Z_NO_FLUSH);
    const std::size_t produced = chunk.size() - zs.avail_out;
    if (total + produced > limit) {
      error = past_limit;
      break;
    }
    total += produced;
    sink(chunk.data(), produced);
    const std::size_t consumed = fed - zs.avail_in;
    if (rc == Z_STREAM_END) {
      // Concatenated gzip members are legal (gzip -c a b > ab.gz): go on with the next one.
      if (consumed < compressed.size() && is_gzip(compressed.subspan(consumed))) {
        if (inflateReset(&zs) != Z_OK) error = "gzip: cannot reset zlib";
        continue;
      }
      finished = true;
      break;
    }
    if (rc == Z_BUF_ERROR ||
        (rc == Z_OK && produced == 0 && zs.avail_in == 0 && fed == compressed.size())) {
      if (zs.avail_in == 0 && fed == compressed.size()) break;  // input ended mid-stream
      continue;
    }
    if (rc != Z_OK) error = fmt::format("gzip: {}", zs.msg ? zs.msg : "corrupt data");
  }
  inflateEnd(&zs);
  if (!error.empty()) throw LoadError(error);
  if (!finished) throw LoadError("gzip data are truncated");
}

}  // namespace

Bytes gunzip(ByteSpan compressed, std::uint64_t max_bytes,
             std::optional<std::uint64_t> exact_size) {
  const std::uint64_t limit = exact_size ? *exact_size : max_bytes;
  if (limit > max_bytes) {
    throw LoadError(
        fmt::format("decompressed data would need {:.3g} GiB, over the memory limit of "
                    "{:.3g} GiB",
                    gib(limit), gib(max_bytes)));
  }
  if (!exact_size) {
    // Of unknown size: a first pass counts the inflated bytes (and refuses a bomb before any
    // memory is taken), the second fills one allocation of exactly that size. A growing buffer
    // would hold up to 1.5 times the limit at its last doubling.
    std::uint64_t size = 0;
    inflate_into(
        compressed, limit,
        fmt::format("gzip data inflate past the memory limit of {:.3g} GiB", gib(max_bytes)),
        [&](const std::byte*, std::size_t n) { size += n; });
    return gunzip(compressed, max_bytes, size);
  }
  Bytes out;
  out.reserve(static_cast<std::size_t>(*exact_size));
  inflate_into(compressed, limit,
               fmt::format("gzip data hold more than the {} bytes expected", limit),
               [&](const std::byte* p, std::size_t n) { out.insert(out.end(), p, p + n); });
  if (out.size() != *exact_size) {
    throw LoadError(
        fmt::format("gzip data hold {} bytes but {} are expected", out.size(), *exact_size));
  }
  return out;
}

Bytes gunzip_prefix(ByteSpan compressed, std::size_t n) {
  Bytes out(n);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) return {};
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data()));
  zs.avail_in = static_cast<uInt>(std::min<std::size_t>(compressed.size(), 1u << 30));
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(n);
  while (zs.avail_out > 0) {
    const int rc = inflate(&zs, Z_NO_FLUSH);
    if (rc != Z_OK) break;
  }
  out.resize(n - zs.avail_out);
  inflateEnd(&zs);
  return out;
}

const char* sample_type_name(SampleType t) {
  switch (t) {
    case SampleType::i8:
      return "int8";
    case SampleType::u8:
      return "uint8";
    case SampleType::i16:
      return "int16";
    case SampleType::u16:
      return "uint16";
    case SampleType::i32:
      return "int32";
    case SampleType::u32:
      return "uint32";
    case SampleType::i64:
      return "int64";
    case SampleType::u64:
      return "uint64";
    case SampleType::f32:
      return "float32";
    case SampleType::f64:
      return "float64";
  }
  return "?";
}

std::size_t sample_size(SampleType t) {
  return with_sample_type(t, [](auto x) { return sizeof(x); });
}

bool is_integer_sample(SampleType t) {
  return t != SampleType::f32 && t != SampleType::f64;
}

Volume decode_samples(ByteSpan data, const Dims& dims, const SampleLayout& layout,
                      std::uint64_t max_bytes, std::vector<std::string>& notes,
                      const std::string& what) {
  const std::size_t size = sample_size(layout.type);
  const std::uint64_t n = check_budget(dims, 1, max_bytes, what);
  const auto needed = checked_product({n, size});
  if (!needed || *needed != data.size()) {
    throw LoadError(fmt::format("{}: {} bytes of data but {}x{}x{} {} need {}", what, data.size(),
                                dims[0], dims[1], dims[2], sample_type_name(layout.type),
                                needed ? fmt::format("{}", *needed) : std::string("more")));
  }
  if (!std::isfinite(layout.slope) || !std::isfinite(layout.inter)) {
    throw LoadError(fmt::format("{}: the value scaling is not finite", what));
  }
  const bool scaled = layout.slope != 1.0 || layout.inter != 0.0;
  const auto count = static_cast<std::size_t>(n);
  std::optional<DType> same;
  if (!scaled && layout.type == SampleType::u8) same = DType::u8;
  if (!scaled && layout.type == SampleType::u16) same = DType::u16;
  if (!scaled && layout.type == SampleType::f32) same = DType::f32;

  DType target = DType::f32;
  std::string note;
  if (same) {
    target = *same;
  } else {
    const ValueStats s = with_sample_type(
        layout.type, [&](auto x) { return scan<decltype(x)>(data.data(), count, layout); });
    const bool integral_source =
        is_integer_sample(layout.type) && s.all_integral && !s.any_nonfinite;
    const std::string source =
        scaled ? fmt::format("{} scaled by {} + {}", sample_type_name(layout.type), layout.slope,
                             layout.inter)
               : std::string(sample_type_name(layout.type));
    const std::string range = s.lo <= s.hi ? fmt::format("values in [{}, {}]", s.lo, s.hi)
                                           : std::string("no finite values");
    if (integral_source && s.lo >= 0 && s.hi <= 255 && size == 1) {
      target = DType::u8;
    } else if (integral_source && s.lo >= 0 && s.hi <= 65535) {
      target = DType::u16;
    }
    bool exact = target != DType::f32;
    if (target == DType::f32) {
      // float32 holds integers up to 2^24 and float32 sources exactly; other values round.
      exact = (layout.type == SampleType::f32 && !scaled) ||
              (s.all_integral && std::max(std::fabs(s.lo), std::fabs(s.hi)) <= 16777216.0);
    }
    if (target == DType::f32 && scaled && s.lo <= s.hi &&
        std::max(std::fabs(s.lo), std::fabs(s.hi)) > std::numeric_limits<float>::max()) {
      throw LoadError(fmt::format(
          "{}: the scaling {} * v + {} takes values to {} ({}), past float32: every such voxel "
          "would be inf",
          what, layout.slope, layout.inter, std::fabs(s.lo) > std::fabs(s.hi) ? s.lo : s.hi,
          range));
    }
    note = fmt::format("{}: {} voxels stored as {} ({}, {})", what, source, dtype_name(target),
                       range, exact ? "exact" : "rounded to the nearest float32");
  }
  Volume v(dims, target, max_bytes);
  with_sample_type(layout.type, [&](auto x) {
    convert<decltype(x)>(data.data(), count, layout, v);
    return 0;
  });
  if (!note.empty()) notes.push_back(note);
  return v;
}

}  // namespace drc
