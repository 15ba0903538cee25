#include "harness/io/load_nrrd.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

namespace drc {

namespace {

std::vector<std::string> split_ws(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_double(const std::string& tok, double& v) {
  const char* first = tok.data();
  const char* last = tok.data() + tok.size();
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec == std::errc() && ptr == last) return true;
  const std::string l = lower_ascii(tok);
  if (l == "nan") {
    v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (l == "inf" || l == "+inf") {
    v = std::numeric_limits<double>::infinity();
    return true;
  }
  if (l == "-inf") {
    v = -std::numeric_limits<double>::infinity();
    return true;
  }
  return false;
}

bool parse_int(const std::string& tok, std::int64_t& v) {
  const char* first = tok.data();
  const char* last = tok.data() + tok.size();
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, v);
  return ec == std::errc() && ptr == last && first != last;
}

std::optional<SampleType> nrrd_type(const std::string& name) {
  static const std::map<std::string, SampleType> kTypes = {
      {"signed char", SampleType::i8},
      {"int8", SampleType::i8},
      {"int8_t", SampleType::i8},
      {"uchar", SampleType::u8},
      {"unsigned char", SampleType::u8},
      {"uint8", SampleType::u8},
      {"uint8_t", SampleType::u8},
      {"short", SampleType::i16},
      {"short int", SampleType::i16},
      {"signed short", SampleType::i16},
      {"signed short int", SampleType::i16},
      {"int16", SampleType::i16},
      {"int16_t", SampleType::i16},
      {"ushort", SampleType::u16},
      {"unsigned short", SampleType::u16},
      {"unsigned short int", SampleType::u16},
      {"uint16", SampleType::u16},
      {"uint16_t", SampleType::u16},
      {"int", SampleType::i32},
      {"signed int", SampleType::i32},
      {"int32", SampleType::i32},
      {"int32_t", SampleType::i32},
      {"uint", SampleType::u32},
      {"unsigned int", SampleType::u32},
      {"uint32", SampleType::u32},
      {"uint32_t", SampleType::u32},
      {"longlong", SampleType::i64},
      {"long long", SampleType::i64},
      {"long long int", SampleType::i64},
      {"signed long long", SampleType::i64},
      {"signed long long int", SampleType::i64},
      {"int64", SampleType::i64},
      {"int64_t", SampleType::i64},
      {"ulonglong", SampleType::u64},
      {"unsigned long long", SampleType::u64},
      {"unsigned long long int", SampleType::u64},
      {"uint64", SampleType::u64},
      {"uint64_t", SampleType::u64},
      {"float", SampleType::f32},
      {"double", SampleType::f64},
  };
  // Inner runs of blanks count as one ("unsigned  char").
  std::string canon;
  for (const auto& w : split_ws(lower_ascii(name))) canon += (canon.empty() ? "" : " ") + w;
  const auto it = kTypes.find(canon);
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

// "(x,y,z)" with optional blanks; or "none".
std::optional<Vec3> parse_vector(const std::string& tok, const std::string& what, bool& none) {
  none = false;
  if (lower_ascii(tok) == "none") {
    none = true;
    return std::nullopt;
  }
  if (tok.size() < 2 || tok.front() != '(' || tok.back() != ')') {
    throw LoadError(fmt::format("{}: bad vector '{}': expected (x,y,z)", what, shown(tok)));
  }
  std::vector<double> c;
  std::string cur;
  for (char ch : tok.substr(1, tok.size() - 2) + ",") {
    if (ch == ',') {
      double v = 0;
      if (!parse_double(trim_blanks(cur), v) || !std::isfinite(v)) {
        throw LoadError(fmt::format("{}: bad vector '{}'", what, shown(tok)));
      }
      c.push_back(v);
      cur.clear();
    } else if (ch != ' ' && ch != '\t') {
      cur += ch;
    }
  }
  if (c.size() != 3) {
    throw LoadError(fmt::format("{}: vector '{}' has {} components; only 3-D space is supported",
                                what, shown(tok), c.size()));
  }
  return Vec3{c[0], c[1], c[2]};
}

// Splits "(1,0,0) (0, 1,0) none" into vectors, blanks inside parentheses allowed.
std::vector<std::string> split_vectors(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  for (char ch : s) {
    if (ch == '(') ++depth;
    if (ch == ')') --depth;
    if ((ch == ' ' || ch == '\t') && depth == 0) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::string_view as_text(ByteSpan b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

// Drops `lines` lines from the front of data.
ByteSpan skip_lines(ByteSpan data, std::int64_t lines, const std::string& what) {
  std::size_t pos = 0;
  for (std::int64_t i = 0; i < lines; ++i) {
    const auto nl = as_text(data).find('\n', pos);
    if (nl == std::string_view::npos) {
      throw LoadError(fmt::format("{}: line skip {} passes the end of the data", what, lines));
    }
    pos = nl + 1;
  }
  return data.subspan(pos);
}

template <class T>
bool store_text_value(double v, std::byte* dst) {
  T t{};
  if constexpr (std::is_integral_v<T>) {
    if (!(v == std::floor(v)) || v < static_cast<double>(std::numeric_limits<T>::min()) ||
        v > static_cast<double>(std::numeric_limits<T>::max())) {
      return false;
    }
    t = static_cast<T>(v);
  } else {
    if constexpr (std::is_same_v<T, float>) {
      if (std::isfinite(v) && std::fabs(v) > std::numeric_limits<float>::max()) return false;
    }
    t = static_cast<T>(v);
  }
  std::memcpy(dst, &t, sizeof(T));
  return true;
}

// Text encoding: whitespace-separated numbers, written out in the native byte order.
Bytes decode_text(ByteSpan data, SampleType type, std::uint64_t count, const std::string& what) {
  const std::size_t size = sample_size(type);
  // n values need at least 2n - 1 characters: refuse before allocating for them.
  if (count > (static_cast<std::uint64_t>(data.size()) + 1) / 2) {
    throw LoadError(
        fmt::format("{}: {} bytes of text data cannot hold the {} values the sizes give", what,
                    data.size(), count));
  }
  Bytes out(static_cast<std::size_t>(count) * size);
  const std::string_view text = as_text(data);
  std::size_t pos = 0;
  std::uint64_t n = 0;
  auto is_space = [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',';
  };
  while (true) {
    while (pos < text.size() && is_space(text[pos])) ++pos;
    if (pos == text.size()) break;
    std::size_t end = pos;
    while (end < text.size() && !is_space(text[end])) ++end;
    const std::string tok(text.substr(pos, end - pos));
    if (n == count) {
      throw LoadError(
          fmt::format("{}: text data hold more than the {} values the sizes give", what, count));
    }
    double v = 0;
    if (!parse_double(tok, v)) {
      throw LoadError(fmt::format("{}: bad number '{}' in text data", what, shown(tok)));
    }
    std::byte* dst = out.data() + n * size;
    bool ok = false;
    switch (type) {
      case SampleType::i8:
        ok = store_text_value<std::int8_t>(v, dst);
        break;
      case SampleType::u8:
        ok = store_text_value<std::uint8_t>(v, dst);
        break;
      case SampleType::i16:
        ok = store_text_value<std::int16_t>(v, dst);
        break;
      case SampleType::u16:
        ok = store_text_value<std::uint16_t>(v, dst);
        break;
      case SampleType::i32:
        ok = store_text_value<std::int32_t>(v, dst);
        break;
      case SampleType::u32:
        ok = store_text_value<std::uint32_t>(v, dst);
        break;
      case SampleType::i64:
        ok = store_text_value<std::int64_t>(v, dst);
        break;
      case SampleType::u64:
        ok = store_text_value<std::uint64_t>(v, dst);
        break;
      case SampleType::f32:
        ok = store_text_value<float>(v, dst);
        break;
      case SampleType::f64:
        ok = store_text_value<double>(v, dst);
        break;
    }
    if (!ok) {
      throw LoadError(fmt::format("{}: text value '{}' does not fit {}", what, shown(tok),
                                  sample_type_name(type)));
    }
    ++n;
    pos = end;
  }
  if (n != count) {
    throw LoadError(
        fmt::format("{}: text data hold {} values but the sizes give {}", what, n, count));
  }
  return out;
}

Bytes decode_hex(ByteSpan data, std::uint64_t bytes, const std::string& what) {
  if (bytes > static_cast<std::uint64_t>(data.size()) / 2) {
    throw LoadError(fmt::format("{}: {} bytes of hex data cannot hold the {} bytes the sizes give",
                                what, data.size(), bytes));
  }
  Bytes out;
  out.reserve(static_cast<std::size_t>(bytes));
  int half = -1;
  for (std::byte b : data) {
    const char c = static_cast<char>(b);
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
    int v = -1;
    if (c >= '0' && c <= '9') v = c - '0';
    if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
    if (c >= 'A' && c <= 'F') v = c - 'A' + 10;
    if (v < 0) throw LoadError(fmt::format("{}: bad character in hex data", what));
    if (half < 0) {
      half = v;
      continue;
    }
    if (out.size() == bytes) {
      throw LoadError(
          fmt::format("{}: hex data hold more than the {} bytes expected", what, bytes));
    }
    out.push_back(static_cast<std::byte>(half * 16 + v));
    half = -1;
  }
  if (half >= 0 || out.size() != bytes) {
    throw LoadError(
        fmt::format("{}: hex data hold {} bytes but {} are expected", what, out.size(), bytes));
  }
  return out;
}

// The most bytes the encoded data (after line skip) may take, by what the header declares; no
// bound (max_bytes) where the format allows any amount (byte skip -1, line skip).
std::uint64_t data_bound(const NrrdHeader& h, std::uint64_t count, std::uint64_t needed,
                         std::uint64_t max_bytes) {
  if (h.line_skip > 0 || h.byte_skip < 0) return max_bytes;
  const auto skip = static_cast<std::uint64_t>(h.byte_skip);
  std::optional<std::uint64_t> bound;
  if (h.encoding == "raw") {
    bound = checked_product({1, skip + needed});
  } else if (h.encoding == "gzip") {
    bound = skip + needed < (std::uint64_t{1} << 62) ? std::optional(gzip_size_bound(skip + needed))
                                                     : std::nullopt;
  } else if (h.encoding == "hex") {
    bound = checked_product({4, needed});  // two digits a byte, with room for any spacing
    if (bound) *bound += skip + 4096;
  } else {  // text: 64 characters a value is generous
    bound = checked_product({64, count});
    if (bound) *bound += skip + 4096;
  }
  return bound ? std::min(*bound, max_bytes) : max_bytes;
}

// The sizes' product, or nullopt when it overflows (parse_nrrd refuses it then).
std::optional<std::uint64_t> sample_count(const NrrdHeader& h) {
  std::uint64_t n = 1;
  for (const std::int64_t s : h.sizes) {
    const auto p = checked_product({n, static_cast<std::uint64_t>(s)});
    if (!p || s <= 0) return std::nullopt;
    n = *p;
  }
  return n;
}

// A detached header (.nhdr) holds only text fields: never more than this.
constexpr std::uint64_t kMaxDetachedHeader = 1 << 24;

}  // namespace

std::uint64_t nrrd_file_bound(ByteSpan head, const std::string& what, std::uint64_t max_bytes) {
  NrrdHeader h;
  try {
    h = parse_nrrd_header(head, what);
  } catch (const LoadError&) {
    if (head.size() < (1u << 16)) throw;  // the whole file was there: parse_nrrd says the same
    return max_bytes;                     // a header longer than the head: no bound from it
  }
  if (!h.data_file.empty()) return std::min(max_bytes, kMaxDetachedHeader);
  const auto count = sample_count(h);
  if (!count) return max_bytes;
  const auto needed = checked_product({*count, sample_size(h.type)});
  if (!needed) return max_bytes;
  const std::uint64_t bound = data_bound(h, *count, *needed, max_bytes);
  return bound >= max_bytes - std::min<std::uint64_t>(max_bytes, h.data_offset)
             ? max_bytes
             : h.data_offset + bound;
}

// Long: one pass over the header lines whose field checks share state (dimension before sizes,
// the per-axis fields against it, duplicates); the field parsers it calls are apart.
NrrdHeader parse_nrrd_header(ByteSpan bytes, const std::string& what) {
  const std::string_view text = as_text(bytes);
  if (text.size() < 8 || text.substr(0, 7) != "NRRD000" || text[7] < '1' || text[7] > '9') {
    throw LoadError(fmt::format("{}: not a NRRD file (no NRRD000x magic)", what));
  }
  NrrdHeader h;
  h.version = text[7] - '0';
  std::size_t pos = text.find('\n');
  if (pos == std::string_view::npos)
    throw LoadError(fmt::format("{}: NRRD header has no fields", what));
  ++pos;
  bool have_type = false, have_dimension = false, have_encoding = false, have_endian = false;
  bool have_sizes = false, blank_found = false;
  std::int64_t dimension = 0;
  std::vector<std::string> units;
  std::map<std::string, int> seen;
  int line_no = 1;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    const bool last_line = nl == std::string_view::npos;
    if (last_line) nl = text.size();
    std::string line(text.substr(pos, nl - pos));
    pos = last_line ? text.size() : nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      blank_found = true;
      h.data_offset = pos;
      break;
    }
    if (line[0] == '#') continue;
    const auto colon_space = line.find(": ");
    const auto colon_eq = line.find(":=");
    if (colon_eq != std::string::npos &&
        (colon_space == std::string::npos || colon_eq < colon_space)) {
      continue;  // key:=value pair, free text for applications
    }
    if (colon_space == std::string::npos) {
      throw LoadError(fmt::format("{}: NRRD header line {} '{}' is not 'field: value'", what,
                                  line_no, shown(line)));
    }
    const std::string field = lower_ascii(trim_blanks(line.substr(0, colon_space)));
    const std::string value = trim_blanks(line.substr(colon_space + 2));
    if (++seen[field] > 1) {
      throw LoadError(fmt::format("{}: NRRD field '{}' appears twice", what, shown(field)));
    }
    const std::string where = fmt::format("{}: NRRD field '{}'", what, field);
    if (field == "type") {
      const auto t = nrrd_type(value);
      if (!t) {
        throw LoadError(
            fmt::format("{}: unsupported type '{}' (scalar types only)", where, shown(value)));
      }
      h.type = *t;
      have_type = true;
    } else if (field == "dimension") {
      if (!parse_int(value, dimension) || dimension < 1 || dimension > 16) {
        throw LoadError(fmt::format("{}: '{}' is not a dimension in 1..16", where, shown(value)));
      }
      have_dimension = true;
    } else if (field == "sizes") {
      for (const auto& tok : split_ws(value)) {
        std::int64_t s = 0;
        if (!parse_int(tok, s) || s < 1) {
          throw LoadError(
              fmt::format("{}: size '{}' is not a positive integer", where, shown(tok)));
        }
        h.sizes.push_back(s);
        if (h.sizes.size() > 16) throw LoadError(fmt::format("{}: more than 16 sizes", where));
      }
      have_sizes = true;
    } else if (field == "encoding") {
      const std::string e = lower_ascii(value);
      if (e == "raw")
        h.encoding = "raw";
      else if (e == "gzip" || e == "gz")
        h.encoding = "gzip";
      else if (e == "text" || e == "txt" || e == "ascii")
        h.encoding = "text";
      else if (e == "hex")
        h.encoding = "hex";
      else if (e == "bzip2" || e == "bz2") {
        throw LoadError(
            fmt::format("{}: bzip2 encoding is not supported (recompress with "
                        "'unu save -e gzip')",
                        where));
      } else {
        throw LoadError(fmt::format("{}: unknown encoding '{}'", where, shown(value)));
      }
      have_encoding = true;
    } else if (field == "endian") {
      const std::string e = lower_ascii(value);
      if (e != "little" && e != "big") {
        throw LoadError(fmt::format("{}: '{}' is neither little nor big", where, shown(value)));
      }
      h.big_endian = e == "big";
      have_endian = true;
    } else if (field == "spacings") {
      for (const auto& tok : split_ws(value)) {
        double s = 0;
        if (!parse_double(tok, s) || std::isinf(s)) {
          throw LoadError(fmt::format("{}: bad spacing '{}'", where, shown(tok)));
        }
        h.spacings.push_back(s);
        if (h.spacings.size() > 16)
          throw LoadError(fmt::format("{}: more than 16 spacings", where));
      }
    } else if (field == "space directions") {
      for (const auto& tok : split_vectors(value)) {
        bool none = false;
        auto v = parse_vector(tok, where, none);
        h.directions.push_back(v);
        if (h.directions.size() > 16)
          throw LoadError(fmt::format("{}: more than 16 vectors", where));
      }
    } else if (field == "space origin") {
      bool none = false;
      h.origin = parse_vector(value, where, none);
    } else if (field == "space") {
      h.space = value;
    } else if (field == "space dimension") {
      std::int64_t sd = 0;
      if (!parse_int(value, sd) || sd != 3) {
        throw LoadError(
            fmt::format("{}: only 3-D space is supported, got '{}'", where, shown(value)));
      }
    } else if (field == "space units") {
      for (const auto& tok : split_ws(value)) {
        std::string u = tok;
        if (u.size() >= 2 && u.front() == '"' && u.back() == '"') u = u.substr(1, u.size() - 2);
        units.push_back(u);
      }
    } else if (field == "data file" || field == "datafile") {
      const auto toks = split_ws(value);
      if (toks.empty()) throw LoadError(fmt::format("{}: empty", where));
      if (toks[0] == "LIST" || (toks.size() > 1 && value.find('%') != std::string::npos)) {
        throw LoadError(
            fmt::format("{}: multi-file data ('{}') is not supported", where, shown(value)));
      }
      h.data_file = value;
    } else if (field == "line skip" || field == "lineskip") {
      if (!parse_int(value, h.line_skip) || h.line_skip < 0) {
        throw LoadError(fmt::format("{}: '{}' is not a count of lines", where, shown(value)));
      }
    } else if (field == "byte skip" || field == "byteskip") {
      if (!parse_int(value, h.byte_skip) || h.byte_skip < -1) {
        throw LoadError(fmt::format("{}: '{}' is not a count of bytes or -1", where, shown(value)));
      }
    } else {
      // content, kinds, centerings, labels, units, min/max, thicknesses, measurement frame, ...
      h.ignored.push_back(field);
    }
  }
  if (!have_type) throw LoadError(fmt::format("{}: NRRD header has no 'type' field", what));
  if (!have_dimension)
    throw LoadError(fmt::format("{}: NRRD header has no 'dimension' field", what));
  if (!have_sizes) throw LoadError(fmt::format("{}: NRRD header has no 'sizes' field", what));
  if (!have_encoding) throw LoadError(fmt::format("{}: NRRD header has no 'encoding' field", what));
  const auto dim = static_cast<std::size_t>(dimension);
  if (h.sizes.size() != dim) {
    throw LoadError(fmt::format("{}: 'sizes' gives {} sizes but 'dimension' is {}", what,
                                h.sizes.size(), dimension));
  }
  if (!h.spacings.empty() && h.spacings.size() != dim) {
    throw LoadError(fmt::format("{}: 'spacings' gives {} values but 'dimension' is {}", what,
                                h.spacings.size(), dimension));
  }
  if (!h.directions.empty() && h.directions.size() != dim) {
    throw LoadError(fmt::format("{}: 'space directions' gives {} vectors but 'dimension' is {}",
                                what, h.directions.size(), dimension));
  }
  if (!have_endian && sample_size(h.type) > 1 && h.encoding != "text") {
    throw LoadError(fmt::format("{}: NRRD header has no 'endian' field, needed for {} data", what,
                                sample_type_name(h.type)));
  }
  if (h.byte_skip == -1 && h.encoding != "raw") {
    throw LoadError(fmt::format("{}: 'byte skip: -1' is only allowed with raw encoding", what));
  }
  if (h.data_file.empty() && !blank_found) {
    throw LoadError(
        fmt::format("{}: NRRD header has neither a 'data file' nor a blank line before "
                    "attached data (truncated?)",
                    what));
  }
  if (h.spacings.empty()) h.spacings.assign(dim, std::numeric_limits<double>::quiet_NaN());
  if (h.directions.empty()) h.directions.assign(dim, std::nullopt);
  if (!units.empty() &&
      std::all_of(units.begin(), units.end(), [&](auto& u) { return u == units[0]; })) {
    h.ignored.push_back("space units=" + units[0]);
  }
  return h;
}

// Long: header, data file(s), encoding, byte order and sample conversion in file order, each step
// commented; the readers it calls are apart.
LoadedVolume parse_nrrd(ByteSpan bytes, const LoadOptions& opt) {
  const std::string what = fmt::format("nrrd '{}'", opt.path);
  const NrrdHeader h = parse_nrrd_header(bytes, what);

  // Index axes: the first three of size > 1 (a 2-D image gets z = 1; extra axes must be size 1).
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < h.sizes.size(); ++i) {
    if (h.sizes[i] > 1) kept.push_back(i);
  }
  if (kept.size() > 3) {
    throw LoadError(fmt::format("{}: {} axes of size > 1; only 3-D scalar volumes are supported",
                                what, kept.size()));
  }
  for (std::size_t i = 0; kept.size() < 3 && i < h.sizes.size(); ++i) {
    if (h.sizes[i] == 1) kept.push_back(i);
  }
  std::sort(kept.begin(), kept.end());
  LoadedVolume out;
  out.format = "nrrd";
  Dims dims{1, 1, 1};
  for (std::size_t a = 0; a < kept.size(); ++a) {
    const std::size_t i = kept[a];
    dims[a] = h.sizes[i];
    Vec3 axis{0, 0, 0};
    if (h.directions[i]) {
      axis = *h.directions[i];
      out.spacing[a] = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    } else {
      const double s = h.spacings[i];
      out.spacing[a] = std::isfinite(s) && s != 0 ? std::fabs(s) : 1.0;
      axis[a] = out.spacing[a];
    }
    out.axes[a] = axis;
  }
  if (h.origin) out.origin = *h.origin;
  for (const auto& f : h.ignored) {
    if (f.rfind("space units=", 0) == 0) out.spacing_unit = f.substr(12);
  }
  const std::uint64_t count = check_budget(dims, sample_size(h.type), opt.max_bytes, what);
  const std::uint64_t needed = count * sample_size(h.type);

  Bytes companion;
  ByteSpan data;
  if (h.data_file.empty()) {
    data = bytes.subspan(h.data_offset);
  } else {
    if (!opt.read_companion) {
      throw LoadError(
          fmt::format("{}: detached data file '{}' cannot be read here", what, shown(h.data_file)));
    }
    companion = opt.read_companion(h.data_file, data_bound(h, count, needed, opt.max_bytes));
    data = companion;
  }
  data = skip_lines(data, h.line_skip, what);

  Bytes decoded;
  if (h.encoding == "raw") {
    if (h.byte_skip == -1) {
      if (data.size() < needed) {
        throw LoadError(
            fmt::format("{}: data hold {} bytes but the sizes need {}", what, data.size(), needed));
      }
      data = data.subspan(data.size() - needed);
    } else {
      if (static_cast<std::uint64_t>(h.byte_skip) > data.size()) {
        throw LoadError(
            fmt::format("{}: byte skip {} passes the end of the data", what, h.byte_skip));
      }
      data = data.subspan(static_cast<std::size_t>(h.byte_skip));
    }
    if (data.size() != needed) {
      throw LoadError(fmt::format(
          "{}: data hold {} bytes but {} {} need {} (truncated or lying "
          "header)",
          what, data.size(), fmt::join(h.sizes, "x"), sample_type_name(h.type), needed));
    }
  } else if (h.encoding == "gzip") {
    // needed and the skip are each below 2^63: the sum cannot wrap.
    const std::uint64_t total = needed + static_cast<std::uint64_t>(h.byte_skip);
    try {
      decoded = gunzip(data, opt.max_bytes, total);
    } catch (const LoadError& e) {
      throw LoadError(fmt::format("{}: {}", what, e.what()));
    }
    data = ByteSpan(decoded).subspan(static_cast<std::size_t>(h.byte_skip));
  } else if (h.encoding == "hex") {
    if (static_cast<std::uint64_t>(h.byte_skip) > data.size()) {
      throw LoadError(
          fmt::format("{}: byte skip {} passes the end of the data", what, h.byte_skip));
    }
    decoded = decode_hex(data.subspan(static_cast<std::size_t>(h.byte_skip)), needed, what);
    data = decoded;
  } else {  // text
    if (static_cast<std::uint64_t>(h.byte_skip) > data.size()) {
      throw LoadError(
          fmt::format("{}: byte skip {} passes the end of the data", what, h.byte_skip));
    }
    decoded = decode_text(data.subspan(static_cast<std::size_t>(h.byte_skip)), h.type, count, what);
    data = decoded;
  }
  SampleLayout layout;
  layout.type = h.type;
  layout.big_endian = h.encoding == "text" ? std::endian::native == std::endian::big : h.big_endian;
  out.volume = decode_samples(data, dims, layout, opt.max_bytes, out.notes, what);
  return out;
}

}  // namespace drc
