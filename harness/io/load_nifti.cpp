#include "harness/io/load_nifti.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>

namespace drc {

namespace {

// Byte offsets of the fields used, from nifti1.h's struct nifti_1_header.
constexpr std::size_t kHeaderSize = 348;
constexpr std::size_t kDim = 40;         // short dim[8]
constexpr std::size_t kDatatype = 70;    // short
constexpr std::size_t kBitpix = 72;      // short
constexpr std::size_t kPixdim = 76;      // float pixdim[8]
constexpr std::size_t kVoxOffset = 108;  // float
constexpr std::size_t kSclSlope = 112;   // float
constexpr std::size_t kSclInter = 116;   // float
constexpr std::size_t kXyztUnits = 123;  // char
constexpr std::size_t kQformCode = 252;  // short
constexpr std::size_t kSformCode = 254;  // short
constexpr std::size_t kQuatern = 256;    // float quatern_b, c, d, qoffset_x, y, z
constexpr std::size_t kSrow = 280;       // float srow_x[4], srow_y[4], srow_z[4]
constexpr std::size_t kMagic = 344;      // char magic[4]

struct Reader {
  ByteSpan b;
  bool swap;
  template <class T>
  T get(std::size_t off) const {
    using U = std::conditional_t<sizeof(T) == 2, std::uint16_t, std::uint32_t>;
    U u;
    std::memcpy(&u, b.data() + off, sizeof(U));
    if (swap)
      u = sizeof(U) == 2 ? static_cast<U>(__builtin_bswap16(static_cast<std::uint16_t>(u)))
                         : static_cast<U>(__builtin_bswap32(static_cast<std::uint32_t>(u)));
    return std::bit_cast<T>(u);
  }
};

struct NiftiType {
  int code;
  const char* name;
  std::optional<SampleType> type;
};

const NiftiType* find_type(int code) {
  static const NiftiType kTypes[] = {
      {1, "binary", std::nullopt},        {2, "uint8", SampleType::u8},
      {4, "int16", SampleType::i16},      {8, "int32", SampleType::i32},
      {16, "float32", SampleType::f32},   {32, "complex64", std::nullopt},
      {64, "float64", SampleType::f64},   {128, "rgb24", std::nullopt},
      {256, "int8", SampleType::i8},      {512, "uint16", SampleType::u16},
      {768, "uint32", SampleType::u32},   {1024, "int64", SampleType::i64},
      {1280, "uint64", SampleType::u64},  {1536, "float128", std::nullopt},
      {1792, "complex128", std::nullopt}, {2048, "complex256", std::nullopt},
      {2304, "rgba32", std::nullopt},
  };
  for (const auto& t : kTypes) {
    if (t.code == code) return &t;
  }
  return nullptr;
}

std::string img_name(const std::string& path) {
  std::string name = std::filesystem::path(path).filename().string();
  for (const char* ext : {".hdr.gz", ".hdr"}) {
    const std::string e = ext;
    if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
      return name.substr(0, name.size() - e.size()) + (e == ".hdr.gz" ? ".img.gz" : ".img");
    }
  }
  return name + ".img";
}

}  // namespace

namespace {

// What the header declares, checked: dims, sample type, where the data start, how many bytes.
struct NiftiInfo {
  Dims dims{1, 1, 1};
  const NiftiType* type = nullptr;
  bool swap = false, single = false;
  std::uint64_t offset = 0, needed = 0;
};

NiftiInfo read_header(ByteSpan bytes, const std::string& what, std::uint64_t max_bytes) {
  if (bytes.empty()) throw LoadError(fmt::format("{}: the file is empty", what));
  if (bytes.size() < kHeaderSize) {
    throw LoadError(fmt::format(
        "{}: {} bytes, shorter than the 348-byte NIfTI-1 header (truncated)", what, bytes.size()));
  }
  NiftiInfo info;
  Reader r{bytes, false};
  const auto sizeof_hdr = r.get<std::int32_t>(0);
  if (sizeof_hdr != 348) {
    r.swap = true;
    const auto swapped = r.get<std::int32_t>(0);
    if (swapped != 348) {
      if (sizeof_hdr == 540 || swapped == 540) {
        throw LoadError(fmt::format("{}: a NIfTI-2 header; only NIfTI-1 is supported", what));
      }
      throw LoadError(
          fmt::format("{}: not a NIfTI-1 file (sizeof_hdr is {}, not 348)", what, sizeof_hdr));
    }
  }
  info.swap = r.swap;
  char magic[4];
  std::memcpy(magic, bytes.data() + kMagic, 4);
  info.single = std::memcmp(magic, "n+1\0", 4) == 0;
  const bool pair = std::memcmp(magic, "ni1\0", 4) == 0;
  if (!info.single && !pair) {
    throw LoadError(
        fmt::format("{}: no NIfTI-1 magic ('n+1' or 'ni1'); ANALYZE 7.5 headers are not "
                    "supported",
                    what));
  }
  const int ndim = r.get<std::int16_t>(kDim);
  if (ndim < 1 || ndim > 7) {
    throw LoadError(fmt::format("{}: dim[0] = {} is not in 1..7", what, ndim));
  }
  for (int i = 1; i <= ndim; ++i) {
    const int d = r.get<std::int16_t>(kDim + 2 * static_cast<std::size_t>(i));
    if (d < 1) throw LoadError(fmt::format("{}: dim[{}] = {} is not positive", what, i, d));
    if (i <= 3) {
      info.dims[static_cast<std::size_t>(i - 1)] = d;
    } else if (d != 1) {
      throw LoadError(
          fmt::format("{}: dim[{}] = {}: {}-D data (time series or vectors) are not "
                      "supported, only 3-D volumes",
                      what, i, d, ndim));
    }
  }
  const int code = r.get<std::int16_t>(kDatatype);
  const NiftiType* t = find_type(code);
  if (!t) throw LoadError(fmt::format("{}: unknown datatype code {}", what, code));
  if (!t->type)
    throw LoadError(fmt::format("{}: datatype {} is not supported (scalar only)", what, t->name));
  const int bitpix = r.get<std::int16_t>(kBitpix);
  if (bitpix != static_cast<int>(8 * sample_size(*t->type))) {
    throw LoadError(fmt::format("{}: bitpix {} contradicts datatype {}", what, bitpix, t->name));
  }
  info.type = t;
  const std::uint64_t count = check_budget(info.dims, sample_size(*t->type), max_bytes, what);
  info.needed = count * sample_size(*t->type);
  const float vox = r.get<float>(kVoxOffset);
  if (!std::isfinite(vox) || vox < 0 || vox != std::floor(vox) || vox > 9.0e15f) {
    throw LoadError(fmt::format("{}: vox_offset {} is not a byte offset", what, vox));
  }
  info.offset = static_cast<std::uint64_t>(vox);
  if (info.single && info.offset < kHeaderSize) {
    throw LoadError(fmt::format("{}: vox_offset {} lies inside the header", what, info.offset));
  }
  return info;
}

// A .hdr of a pair holds the header and its extensions, never more than this.
constexpr std::uint64_t kMaxPairHeader = 1 << 24;

}  // namespace

std::uint64_t nifti_file_bound(ByteSpan head, const std::string& what, std::uint64_t max_bytes) {
  const bool gz = is_gzip(head);
  const Bytes inflated = gz ? gunzip_prefix(head, kHeaderSize) : Bytes();
  const NiftiInfo info = read_header(gz ? ByteSpan(inflated) : head, what, max_bytes);
  const std::uint64_t declared = info.single ? info.offset + info.needed : kMaxPairHeader;
  return std::min(max_bytes, gz ? gzip_size_bound(declared) : declared);
}

// Long: the one path from bytes to volume (gzip, pair, extensions, scaling) in file order, each
// step commented; its header and sample readers are apart.
LoadedVolume parse_nifti(ByteSpan input, const LoadOptions& opt) {
  const std::string what = fmt::format("nifti '{}'", opt.path);
  Bytes inflated;
  ByteSpan bytes = input;
  if (is_gzip(input)) {
    // Inflate the header first: the stream is inflated only as far as the header declares.
    const Bytes head = gunzip_prefix(input, kHeaderSize);
    if (head.size() < kHeaderSize) {
      throw LoadError(fmt::format(
          "{}: its gzip stream inflates to {} bytes, shorter than the {}-byte NIfTI-1 header "
          "(truncated or corrupt gzip)",
          what, head.size(), kHeaderSize));
    }
    const NiftiInfo info = read_header(head, what, opt.max_bytes);
    try {
      inflated = info.single ? gunzip(input, opt.max_bytes, info.offset + info.needed)
                             : gunzip(input, std::min(opt.max_bytes, kMaxPairHeader));
    } catch (const LoadError& e) {
      throw LoadError(fmt::format("{}: {}", what, e.what()));
    }
    bytes = inflated;
  }
  const NiftiInfo info = read_header(bytes, what, opt.max_bytes);
  const Reader r{bytes, info.swap};
  const bool pair = !info.single;
  const Dims& dims = info.dims;
  const NiftiType* t = info.type;
  const std::uint64_t needed = info.needed;
  const std::uint64_t offset = info.offset;
  LoadedVolume out;
  out.format = "nifti";
  Bytes companion;
  ByteSpan data_file = bytes;
  if (pair) {
    if (!opt.read_companion) {
      throw LoadError(
          fmt::format("{}: the image file of this .hdr/.img pair cannot be read here", what));
    }
    const std::uint64_t declared = offset + needed;
    companion =
        opt.read_companion(img_name(opt.path), std::min(opt.max_bytes, gzip_size_bound(declared)));
    if (is_gzip(companion)) {
      try {
        companion = gunzip(companion, opt.max_bytes, declared);
      } catch (const LoadError& e) {
        throw LoadError(fmt::format("{}: {}", what, e.what()));
      }
    }
    data_file = companion;
  }
  if (offset > data_file.size() || data_file.size() - offset < needed) {
    throw LoadError(
        fmt::format("{}: {} bytes of data after vox_offset {} but {}x{}x{} {} need {} "
                    "(truncated or lying header)",
                    what, offset > data_file.size() ? 0 : data_file.size() - offset, offset,
                    dims[0], dims[1], dims[2], t->name, needed));
  }
  if (data_file.size() - offset > needed) {
    throw LoadError(fmt::format(
        "{}: {} bytes of data after vox_offset {} but {}x{}x{} {} need only "
        "{} (lying header)",
        what, data_file.size() - offset, offset, dims[0], dims[1], dims[2], t->name, needed));
  }
  SampleLayout layout;
  layout.type = *t->type;
  layout.big_endian = r.swap != (std::endian::native == std::endian::big);
  const float slope = r.get<float>(kSclSlope), inter = r.get<float>(kSclInter);
  if (std::isfinite(slope) && slope != 0) {  // 0 means "no scaling" in the standard
    layout.slope = slope;
    layout.inter = std::isfinite(inter) ? inter : 0.0;
  }
  out.volume = decode_samples(
      data_file.subspan(static_cast<std::size_t>(offset), static_cast<std::size_t>(needed)), dims,
      layout, opt.max_bytes, out.notes, what);

  for (std::size_t a = 0; a < 3; ++a) {
    const float p = r.get<float>(kPixdim + 4 * (a + 1));
    out.spacing[a] = std::isfinite(p) && p != 0 ? std::fabs(p) : 1.0;
  }
  static const std::string kUnits[8] = {"", "m", "mm", "um", "", "", "", ""};
  out.spacing_unit = kUnits[std::to_integer<int>(bytes[kXyztUnits]) & 7];
  auto finite3 = [](const Vec3& v) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
  };
  if (r.get<std::int16_t>(kSformCode) > 0) {
    std::array<Vec3, 3> axes{};
    Vec3 origin{};
    for (std::size_t row = 0; row < 3; ++row) {
      for (std::size_t col = 0; col < 3; ++col) {
        axes[col][row] = r.get<float>(kSrow + 16 * row + 4 * col);
      }
      origin[row] = r.get<float>(kSrow + 16 * row + 12);
    }
    if (finite3(axes[0]) && finite3(axes[1]) && finite3(axes[2]) && finite3(origin)) {
      out.axes = axes;
      out.origin = origin;
    }
  } else if (r.get<std::int16_t>(kQformCode) > 0) {
    // The standard's quaternion: a = sqrt(1 - b^2 - c^2 - d^2), qfac = pixdim[0] (-1 or 1).
    const double b = r.get<float>(kQuatern), c = r.get<float>(kQuatern + 4),
                 d = r.get<float>(kQuatern + 8);
    const double aa = 1.0 - (b * b + c * c + d * d);
    const double a = aa > 0 ? std::sqrt(aa) : 0.0;
    const double qfac = r.get<float>(kPixdim) < 0 ? -1.0 : 1.0;
    const double R[3][3] = {
        {a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
        {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
        {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b}};
    std::array<Vec3, 3> axes{};
    for (std::size_t col = 0; col < 3; ++col) {
      const double s = out.spacing[col] * (col == 2 ? qfac : 1.0);
      for (std::size_t row = 0; row < 3; ++row) axes[col][row] = R[row][col] * s;
    }
    const Vec3 origin{r.get<float>(kQuatern + 12), r.get<float>(kQuatern + 16),
                      r.get<float>(kQuatern + 20)};
    if (finite3(axes[0]) && finite3(axes[1]) && finite3(axes[2]) && finite3(origin)) {
      out.axes = axes;
      out.origin = origin;
    }
  } else {
    for (std::size_t a = 0; a < 3; ++a) {
      out.axes[a] = {0, 0, 0};
      out.axes[a][a] = out.spacing[a];
    }
  }
  return out;
}

}  // namespace drc
