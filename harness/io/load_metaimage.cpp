#include "harness/io/load_metaimage.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace drc {

namespace {

std::vector<double> numbers(const std::string& value, const std::string& key,
                            const std::string& what) {
  std::istringstream in(value);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(tok, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != tok.size() || !std::isfinite(x)) {
      throw LoadError(fmt::format("{}: bad number '{}' in {}", what, shown(tok, 60), key));
    }
    v.push_back(x);
    if (v.size() > 16) throw LoadError(fmt::format("{}: too many values in {}", what, key));
  }
  return v;
}

bool boolean(const std::string& value, const std::string& key, const std::string& what) {
  std::string v = value;
  std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return std::tolower(c); });
  if (v == "true" || v == "1") return true;
  if (v == "false" || v == "0") return false;
  throw LoadError(
      fmt::format("{}: {} must be True or False, got '{}'", what, key, shown(value, 60)));
}

SampleType element_type(const std::string& v, const std::string& what) {
  static const std::map<std::string, SampleType> kTypes = {
      {"MET_CHAR", SampleType::i8},       {"MET_UCHAR", SampleType::u8},
      {"MET_SHORT", SampleType::i16},     {"MET_USHORT", SampleType::u16},
      {"MET_INT", SampleType::i32},       {"MET_UINT", SampleType::u32},
      {"MET_LONG", SampleType::i32},      {"MET_ULONG", SampleType::u32},
      {"MET_LONG_LONG", SampleType::i64}, {"MET_ULONG_LONG", SampleType::u64},
      {"MET_FLOAT", SampleType::f32},     {"MET_DOUBLE", SampleType::f64}};
  const auto it = kTypes.find(v);
  if (it == kTypes.end()) {
    throw LoadError(fmt::format("{}: unsupported ElementType '{}' (scalar MET_CHAR ... MET_DOUBLE)",
                                what, shown(v, 60)));
  }
  return it->second;
}

}  // namespace

LoadedVolume parse_metaimage(ByteSpan bytes, const LoadOptions& opt) {
  const std::string what = fmt::format("metaimage '{}'", opt.path);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  std::map<std::string, std::string> fields;
  std::size_t pos = 0;
  std::size_t data_offset = 0;
  bool found_data_file = false;
  int lines = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string line(text.substr(pos, nl - pos));
    pos = nl + 1;
    if (++lines > 1000) throw LoadError(fmt::format("{}: header has more than 1000 lines", what));
    if (trim_blanks(line).empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      throw LoadError(
          fmt::format("{}: header line {} '{}' is not 'Key = Value' (binary data "
                      "before ElementDataFile?)",
                      what, lines, shown(line, 60)));
    }
    const std::string key = trim_blanks(line.substr(0, eq)),
                      value = trim_blanks(line.substr(eq + 1));
    if (key.empty()) throw LoadError(fmt::format("{}: header line {} has no key", what, lines));
    if (!fields.emplace(key, value).second) {
      throw LoadError(fmt::format("{}: field '{}' given twice", what, shown(key, 60)));
    }
    if (key == "ElementDataFile") {
      found_data_file = true;
      data_offset = std::min(pos, text.size());
      break;
    }
  }
  if (!found_data_file) {
    throw LoadError(
        fmt::format("{}: no ElementDataFile field (not MetaImage, or truncated)", what));
  }
  auto need = [&](const char* key) -> const std::string& {
    const auto it = fields.find(key);
    if (it == fields.end())
      throw LoadError(fmt::format("{}: required field {} missing", what, key));
    return it->second;
  };
  auto get = [&](std::initializer_list<const char*> keys) -> const std::string* {
    const std::string* found = nullptr;
    for (const char* k : keys) {
      const auto it = fields.find(k);
      if (it == fields.end()) continue;
      if (found) throw LoadError(fmt::format("{}: {} given under two names", what, k));
      found = &it->second;
    }
    return found;
  };
  if (const auto* t = get({"ObjectType"}); t && *t != "Image") {
    throw LoadError(fmt::format("{}: ObjectType '{}' is not Image", what, shown(*t, 60)));
  }
  const auto ndims = numbers(need("NDims"), "NDims", what);
  if (ndims.size() != 1 || (ndims[0] != 2 && ndims[0] != 3)) {
    throw LoadError(
        fmt::format("{}: NDims must be 2 or 3, got '{}'", what, shown(fields["NDims"], 60)));
  }
  const auto n = static_cast<std::size_t>(ndims[0]);
  const auto sizes = numbers(need("DimSize"), "DimSize", what);
  if (sizes.size() != n) {
    throw LoadError(fmt::format("{}: DimSize gives {} sizes for NDims {}", what, sizes.size(), n));
  }
  Dims dims{1, 1, 1};
  for (std::size_t a = 0; a < n; ++a) {
    if (sizes[a] < 1 || sizes[a] > 1e15 || sizes[a] != std::floor(sizes[a])) {
      throw LoadError(fmt::format("{}: DimSize {} is not a positive integer", what, sizes[a]));
    }
    dims[a] = static_cast<std::int64_t>(sizes[a]);
  }
  const SampleType type = element_type(need("ElementType"), what);
  if (const auto* c = get({"ElementNumberOfChannels"})) {
    const auto ch = numbers(*c, "ElementNumberOfChannels", what);
    if (ch.size() != 1 || ch[0] != 1) {
      throw LoadError(
          fmt::format("{}: {} channels per voxel; only scalar volumes", what, shown(*c, 60)));
    }
  }
  if (const auto* b = get({"BinaryData"}); b && !boolean(*b, "BinaryData", what)) {
    throw LoadError(fmt::format("{}: BinaryData = False (text voxels) is not supported", what));
  }
  bool msb = false;
  if (const auto* b = get({"BinaryDataByteOrderMSB", "ElementByteOrderMSB"})) {
    msb = boolean(*b, "BinaryDataByteOrderMSB", what);
  }
  bool compressed = false;
  if (const auto* c = get({"CompressedData"})) compressed = boolean(*c, "CompressedData", what);

  LoadedVolume out;
  out.format = "metaimage";
  if (const auto* s = get({"ElementSpacing", "ElementSize"})) {
    const auto v = numbers(*s, "ElementSpacing", what);
    if (v.size() != n) {
      throw LoadError(
          fmt::format("{}: ElementSpacing gives {} values for NDims {}", what, v.size(), n));
    }
    for (std::size_t a = 0; a < n; ++a) {
      if (!(v[a] != 0)) throw LoadError(fmt::format("{}: ElementSpacing {} is zero", what, a));
      out.spacing[a] = std::fabs(v[a]);
    }
  }
  for (std::size_t a = 0; a < 3; ++a) {
    out.axes[a] = {0, 0, 0};
    out.axes[a][a] = out.spacing[a];
  }
  if (const auto* m = get({"TransformMatrix", "Rotation", "Orientation"})) {
    const auto v = numbers(*m, "TransformMatrix", what);
    if (v.size() != n * n) {
      throw LoadError(
          fmt::format("{}: TransformMatrix gives {} values for NDims {}", what, v.size(), n));
    }
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t r = 0; r < n; ++r) out.axes[a][r] = v[a * n + r] * out.spacing[a];
    }
  }
  if (const auto* o = get({"Offset", "Position", "Origin"})) {
    const auto v = numbers(*o, "Offset", what);
    if (v.size() != n) throw LoadError(fmt::format("{}: Offset gives {} values", what, v.size()));
    for (std::size_t a = 0; a < n; ++a) out.origin[a] = v[a];
  }
  if (const auto* u = get({"ElementSpacingUnits", "Units"})) out.spacing_unit = *u;

  const std::uint64_t count = check_budget(dims, sample_size(type), opt.max_bytes, what);
  const std::uint64_t needed = count * sample_size(type);
  const std::string& file = need("ElementDataFile");
  Bytes companion;
  ByteSpan data;
  if (file == "LOCAL" || file == "Local" || file == "local") {
    data = bytes.subspan(data_offset);
  } else if (file == "LIST" || file.find('%') != std::string::npos ||
             file.find(' ') != std::string::npos) {
    throw LoadError(fmt::format(
        "{}: ElementDataFile '{}': lists and file patterns (one file per slice) are not supported",
        what, shown(file, 60)));
  } else {
    if (!opt.read_companion) {
      throw LoadError(fmt::format("{}: data file '{}' cannot be read here", what, shown(file, 60)));
    }
    companion = opt.read_companion(file, opt.max_bytes);
    data = companion;
  }
  std::int64_t header_size = 0;
  if (const auto* h = get({"HeaderSize"})) {
    const auto v = numbers(*h, "HeaderSize", what);
    if (v.size() != 1 || v[0] < -1 || v[0] != std::floor(v[0]) || v[0] > 1e15) {
      throw LoadError(fmt::format("{}: HeaderSize must be -1 or a byte count", what));
    }
    header_size = static_cast<std::int64_t>(v[0]);
  }
  Bytes inflated;
  if (compressed) {
    if (header_size > 0) {
      if (static_cast<std::uint64_t>(header_size) > data.size())
        throw LoadError(
            fmt::format("{}: HeaderSize {} passes the end of the data", what, header_size));
      data = data.subspan(static_cast<std::size_t>(header_size));
    }
    if (const auto* cs = get({"CompressedDataSize"})) {
      const auto v = numbers(*cs, "CompressedDataSize", what);
      if (v.size() != 1 || v[0] < 0 || v[0] > static_cast<double>(data.size())) {
        throw LoadError(fmt::format("{}: CompressedDataSize {} passes the {} bytes of data", what,
                                    shown(*cs, 60), data.size()));
      }
      data = data.subspan(0, static_cast<std::size_t>(v[0]));
    }
    try {
      inflated = gunzip(data, opt.max_bytes, needed);
    } catch (const LoadError& e) {
      throw LoadError(fmt::format("{}: {}", what, e.what()));
    }
    data = inflated;
  } else if (header_size == -1) {
    if (data.size() < needed) {
      throw LoadError(
          fmt::format("{}: data hold {} bytes but DimSize needs {}", what, data.size(), needed));
    }
    data = data.subspan(data.size() - needed);
  } else {
    if (static_cast<std::uint64_t>(header_size) > data.size()) {
      throw LoadError(
          fmt::format("{}: HeaderSize {} passes the end of the data", what, header_size));
    }
    data = data.subspan(static_cast<std::size_t>(header_size));
  }
  if (data.size() != needed) {
    throw LoadError(
        fmt::format("{}: data hold {} bytes but {}x{}x{} {} need {} (truncated or "
                    "lying header)",
                    what, data.size(), dims[0], dims[1], dims[2], sample_type_name(type), needed));
  }
  SampleLayout layout;
  layout.type = type;
  layout.big_endian = msb;
  out.volume = decode_samples(data, dims, layout, opt.max_bytes, out.notes, what);
  return out;
}

}  // namespace drc
