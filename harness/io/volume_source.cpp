#include "harness/io/volume_source.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "harness/io/atomic_file.hpp"
#include "harness/io/load_common.hpp"
#include "harness/io/load_dicom.hpp"
#include "harness/io/load_metaimage.hpp"
#include "harness/io/load_molecule.hpp"
#include "harness/io/load_nifti.hpp"
#include "harness/io/load_nrrd.hpp"
#include "harness/io/load_pdb.hpp"
#include "harness/io/load_raw.hpp"
#include "harness/io/load_vdb.hpp"
#include "harness/io/load_xyz.hpp"
#include "harness/scenes/generators.hpp"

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
      throw std::invalid_argument(
          fmt::format("bad {} '{}': expected integers separated by commas", what, s));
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
  if (v.size() != 3)
    throw std::invalid_argument(fmt::format("bad direction '{}': expected DX,DY,DZ", s));
  return {v[0], v[1], v[2]};
}

void parse_param(const std::string& s, std::map<std::string, std::string>& params) {
  const auto eq = s.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument(fmt::format("bad parameter '{}': expected name=value", s));
  }
  const std::string name = s.substr(0, eq);
  if (!params.emplace(name, s.substr(eq + 1)).second) {
    throw std::invalid_argument(fmt::format("parameter '{}' given twice", name));
  }
}

std::string VolumeSource::describe() const {
  std::string out;
  if (!scene.empty()) {
    out = fmt::format("scene {} {}x{}x{} seed {}", scene, dims[0], dims[1], dims[2], seed);
  } else {
    out = fmt::format("{} {}", format.empty() ? "file" : format, file);
  }
  for (const auto& [k, v] : params) out += fmt::format(" {}={}", k, v);
  if (resample) {
    out += fmt::format(" resampled to {}x{}x{} ({})", (*resample)[0], (*resample)[1],
                       (*resample)[2], filter_name(filter));
  }
  return out;
}

const std::vector<FormatInfo>& formats_table() {
  static const std::vector<FormatInfo> table = {
      {"raw", ".raw (.raw.gz)",
       "headerless voxels, x fastest, little-endian; dims and type from name_XxYxZ_type.raw or "
       "--dims/--dtype"},
      {"nrrd", ".nrrd .nhdr",
       "NRRD0001-5: attached or detached data, raw/gzip/text/hex encodings, any scalar type, "
       "either endianness; spacings and space directions recorded"},
      {"nifti", ".nii .nii.gz .hdr",
       "NIfTI-1: either byte order, uint8..float64, scl_slope/scl_inter, pixdim spacing, "
       "sform/qform recorded; .hdr/.img pairs"},
      {"metaimage", ".mha .mhd",
       "MetaImage (ITK): attached (.mha) or detached (.mhd) data, zlib compression, any scalar "
       "type, either byte order; ElementSpacing applied, TransformMatrix axis-aligned only"},
      {"vdb", ".vdb",
       "OpenVDB (when built with libopenvdb-dev): the first float or bool grid (param grid=NAME), "
       "densified over its active box within --max-memory; voxel size applied"},
      {"dicom", "a directory",
       "DICOM series through GDCM (when built with libgdcm-dev): single-frame grey slices of one "
       "series sorted by position, Rescale Slope/Intercept, Pixel Spacing and slice step applied"},
      {"pdb", ".pdb .ent (.gz)",
       "Protein Data Bank ATOM/HETATM records (first model), voxelized as van der Waals spheres; "
       "params voxel, size, margin, radius_scale, bonds, bond_radius, water"},
      {"xyz", ".xyz (.gz)",
       "XYZ molecule (count, comment, element x y z in Å), voxelized like pdb; same params but "
       "water"},
  };
  return table;
}

namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

std::string format_from_extension(std::string name) {
  name = lower_ascii(name);
  if (ends_with(name, ".gz")) name.resize(name.size() - 3);
  if (ends_with(name, ".raw")) return "raw";
  if (ends_with(name, ".nrrd") || ends_with(name, ".nhdr")) return "nrrd";
  if (ends_with(name, ".nii") || ends_with(name, ".hdr")) return "nifti";
  if (ends_with(name, ".mha") || ends_with(name, ".mhd")) return "metaimage";
  if (ends_with(name, ".vdb")) return "vdb";
  if (ends_with(name, ".pdb") || ends_with(name, ".ent")) return "pdb";
  if (ends_with(name, ".xyz")) return "xyz";
  return "";
}

std::string format_from_content(const Bytes& head) {
  const std::string_view t(reinterpret_cast<const char*>(head.data()), head.size());
  if (t.rfind("NRRD000", 0) == 0) return "nrrd";
  if (t.size() >= 8 && t.substr(0, 8) == std::string_view(" BDV\0\0\0\0", 8)) return "vdb";
  if (t.rfind("ObjectType = Image", 0) == 0 || t.rfind("NDims = ", 0) == 0) return "metaimage";
  if (head.size() >= 348) {
    const auto* b = reinterpret_cast<const unsigned char*>(head.data());
    const std::uint32_t le =
        b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
    const std::uint32_t be =
        b[3] | (b[2] << 8) | (b[1] << 16) | (static_cast<std::uint32_t>(b[0]) << 24);
    if ((le == 348 || be == 348) && (t.substr(344, 3) == "n+1" || t.substr(344, 3) == "ni1"))
      return "nifti";
  }
  // Text: PDB records, or an XYZ atom count followed by a comment and "El x y z".
  std::vector<std::string_view> lines;
  std::size_t pos = 0;
  while (pos < t.size() && lines.size() < 64) {
    std::size_t nl = t.find('\n', pos);
    if (nl == std::string_view::npos) nl = t.size();
    lines.push_back(t.substr(pos, nl - pos));
    pos = nl + 1;
  }
  for (auto l : lines) {
    for (const char* rec : {"ATOM  ", "HETATM", "HEADER", "CRYST1", "COMPND", "REMARK", "MODEL "}) {
      if (l.rfind(rec, 0) == 0) return "pdb";
    }
  }
  std::size_t first = 0;
  while (first < lines.size() && lines[first].find_first_not_of(" \t\r") == std::string_view::npos)
    ++first;
  if (first + 2 < lines.size()) {
    const auto l = lines[first];
    const auto b = l.find_first_not_of(" \t");
    const auto e = l.find_last_not_of(" \t\r");
    std::int64_t n = 0;
    if (b != std::string_view::npos) {
      auto [ptr, ec] = std::from_chars(l.data() + b, l.data() + e + 1, n);
      if (ec == std::errc() && ptr == l.data() + e + 1 && n > 0) return "xyz";
    }
  }
  return "";
}

Bytes read_head(const std::string& path, std::size_t n) {
  return read_file_head(path, n);
}

LoadOptions load_options(const VolumeSource& s) {
  LoadOptions opt;
  opt.path = s.file;
  opt.max_bytes = s.max_bytes;
  const std::string file = s.file;
  const std::uint64_t memory = s.max_bytes;
  opt.read_companion = [file, memory](const std::string& name, std::uint64_t limit) {
    const std::string path = companion_path(file, name);
    const std::uint64_t size = InputFile(path).size();
    if (size > limit && limit < memory) {
      throw LoadError(
          fmt::format("data file '{}' of '{}' has {} bytes, more than the {} its header declares",
                      path, file, size, limit));
    }
    return read_file_bytes(path, limit);
  };
  return opt;
}

// A file that may be gzip-compressed, inflated to at most `inflated_limit` bytes (what its
// header or name declares; the inflation stops one chunk past it).
Bytes read_maybe_gzip(const std::string& path, std::uint64_t max_bytes,
                      std::uint64_t inflated_limit, std::optional<std::uint64_t> exact = {}) {
  const std::uint64_t limit = std::min(max_bytes, inflated_limit);
  const std::uint64_t size = InputFile(path).size();
  const std::uint64_t compressed_limit = std::min(max_bytes, gzip_size_bound(limit));
  const char* why = exact ? "its dims declare" : "this kind of file may hold";
  if (size > compressed_limit) {
    throw LoadError(
        fmt::format("'{}' has {} bytes, more than even a gzip stream of the {} bytes {} "
                    "can take",
                    path, size, limit, why));
  }
  Bytes b = read_file_bytes(path, compressed_limit);
  if (!is_gzip(b)) {
    if (b.size() > limit) {
      throw LoadError(
          fmt::format("'{}' has {} bytes, more than the {} bytes {}", path, b.size(), limit, why));
    }
    return b;
  }
  try {
    return exact ? gunzip(b, max_bytes, *exact) : gunzip(b, limit);
  } catch (const LoadError& e) {
    throw LoadError(fmt::format("'{}': {}", path, e.what()));
  }
}

LoadedVolume load_builtin(const VolumeSource& source) {
  LoadedVolume out;
  if (source.dims[0] <= 0 || source.dims[1] <= 0 || source.dims[2] <= 0) {
    throw std::invalid_argument("a scene needs positive dims (--dims)");
  }
  if (find_generator(source.scene)) {
    out.volume = generate(source.scene, source.dims, source.seed, source.params, source.max_bytes);
    out.format = "generator";
    return out;
  }
  const bool analytic = std::any_of(scene_table().begin(), scene_table().end(),
                                    [&](const SceneInfo& s) { return source.scene == s.name; });
  if (!analytic) {
    std::vector<std::string> known;
    for (const auto& s : scene_table()) known.emplace_back(s.name);
    for (const auto& g : generator_table()) known.emplace_back(g.name);
    throw std::invalid_argument(fmt::format("unknown scene '{}': known scenes are {}", source.scene,
                                            fmt::join(known, ", ")));
  }
  ParamReader params(source.params, "scene " + source.scene);
  // value=V: every primitive takes the value V, a binary volume (V inside, 0 outside) whose fair
  // iso-value for an interpolating kernel is V / 2 (the accuracy study's setting).
  const bool binary = params.has("value");
  const double value = params.real("value", 255, 1, 255);
  params.finish();
  check_budget(source.dims, 1, source.max_bytes, "scene " + source.scene);
  out.scene = make_scene(source.scene, source.dims, source.seed);
  if (binary) {
    for (Sphere& s : out.scene->spheres) s.value = value;
    for (Cylinder& c : out.scene->cylinders) c.value = value;
  }
  out.volume = voxelize(*out.scene, source.dims);
  out.format = "scene";
  return out;
}

// The whole file, once its size is checked against what its header declares (`bound`).
Bytes read_declared(const std::string& path, std::uint64_t bound, std::uint64_t max_bytes,
                    const std::string& what) {
  const std::uint64_t size = InputFile(path).size();
  if (size > bound && bound < max_bytes) {
    throw LoadError(fmt::format("{}: the file has {} bytes, more than the {} its header declares",
                                what, size, bound));
  }
  return read_file_bytes(path, bound);
}

// What is read of a file before its header says how large it may be.
constexpr std::size_t kHeadBytes = 1 << 16;

LoadedVolume load_file(const VolumeSource& source) {
  register_input(source.file);
  const bool raw_hints = source.dims[0] > 0 || source.dtype.has_value();
  const std::string format = detect_format(source.file, source.format, raw_hints);
  if (source.dtype && format != "raw") {
    throw std::invalid_argument(
        fmt::format("--dtype applies to raw files; '{}' is {}", source.file, format));
  }
  if (source.dims[0] > 0 && (format == "nrrd" || format == "nifti" || format == "metaimage" ||
                             format == "vdb" || format == "dicom")) {
    throw std::invalid_argument(fmt::format(
        "--dims does not apply to {} files, which carry their own dims; use --resample X,Y,Z",
        format));
  }
  LoadedVolume out;
  const std::string what = fmt::format("{} '{}'", format, source.file);
  if (format == "raw") {
    ParamReader(source.params, "raw").finish();
    Dims dims = source.dims;
    std::optional<DType> dtype = source.dtype;
    std::string name = source.file;
    if (ends_with(lower_ascii(name), ".gz")) name.resize(name.size() - 3);
    const RawSpec spec = parse_raw_name(name);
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
    check_budget(dims, dtype_size(*dtype), source.max_bytes, what);
    if (is_gzip(read_head(source.file, 2))) {
      const std::uint64_t needed = static_cast<std::uint64_t>(dims[0]) *
                                   static_cast<std::uint64_t>(dims[1]) *
                                   static_cast<std::uint64_t>(dims[2]) * dtype_size(*dtype);
      out.volume = parse_raw(read_maybe_gzip(source.file, source.max_bytes, needed, needed), dims,
                             *dtype, source.max_bytes, what);
    } else {
      out.volume = load_raw(source.file, dims, *dtype, source.max_bytes);
    }
  } else if (format == "nrrd") {
    ParamReader(source.params, "nrrd").finish();
    const std::uint64_t bound =
        nrrd_file_bound(read_head(source.file, kHeadBytes), what, source.max_bytes);
    out =
        parse_nrrd(read_declared(source.file, bound, source.max_bytes, what), load_options(source));
    out.spacing_applies = true;
  } else if (format == "nifti") {
    ParamReader(source.params, "nifti").finish();
    const std::uint64_t bound =
        nifti_file_bound(read_head(source.file, kHeadBytes), what, source.max_bytes);
    out = parse_nifti(read_declared(source.file, bound, source.max_bytes, what),
                      load_options(source));
    out.spacing_applies = true;
  } else if (format == "dicom") {
    ParamReader(source.params, "dicom").finish();
    out = load_dicom_series(source.file, source.max_bytes);
    out.spacing_applies = true;
  } else if (format == "vdb") {
    std::map<std::string, std::string> rest = source.params;
    std::string grid;
    if (auto it = rest.find("grid"); it != rest.end()) {
      grid = it->second;
      rest.erase(it);
    }
    ParamReader(rest, "vdb").finish();
    out = load_vdb(source.file, grid, source.max_bytes);
    out.spacing_applies = true;
  } else if (format == "metaimage") {
    ParamReader(source.params, "metaimage").finish();
    out = parse_metaimage(read_file_bytes(source.file, source.max_bytes), load_options(source));
    out.spacing_applies = true;
  } else {
    const bool pdb = format == "pdb";
    ParamReader p(source.params, format);
    const MoleculeGrid grid = molecule_grid(p, source.dims, pdb);
    p.finish();
    const Bytes bytes = read_maybe_gzip(source.file, source.max_bytes, kMaxMoleculeText);
    const Molecule m = pdb ? parse_pdb(bytes, what, grid.water) : parse_xyz(bytes, what);
    out = voxelize_molecule(m, grid, source.max_bytes, what);
  }
  out.format = format;
  return out;
}

}  // namespace

std::string detect_format(const std::string& path, const std::string& forced,
                          bool raw_hints_given) {
  if (!forced.empty()) {
    for (const auto& f : formats_table()) {
      if (forced == f.name) return forced;
    }
    std::vector<std::string> names;
    for (const auto& f : formats_table()) names.emplace_back(f.name);
    throw std::invalid_argument(
        fmt::format("unknown format '{}': expected one of {}", forced, fmt::join(names, ", ")));
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    // A directory is a DICOM series, unless its name says it is meant to be a file.
    const std::string named =
        format_from_extension(std::filesystem::path(path).filename().string());
    if (!named.empty()) {
      throw std::invalid_argument(
          fmt::format("'{}' is a directory, not a {} file (a directory is read as a DICOM series)",
                      path, named));
    }
    return "dicom";
  }
  (void)InputFile(path);  // a regular file (a FIFO or device is refused, never waited on)
  std::string by_name = format_from_extension(std::filesystem::path(path).filename().string());
  if (!by_name.empty()) return by_name;
  Bytes head = read_head(path, 4096);
  if (head.empty() && !raw_hints_given)
    throw std::invalid_argument(fmt::format("'{}' is empty", path));
  if (is_gzip(head)) head = gunzip_prefix(read_head(path, 1 << 20), 4096);
  std::string by_content = format_from_content(head);
  if (!by_content.empty()) return by_content;
  if (raw_hints_given) return "raw";
  std::vector<std::string> names;
  for (const auto& f : formats_table()) names.emplace_back(f.name);
  throw std::invalid_argument(fmt::format(
      "cannot tell the format of '{}' from its name or content: give --format {} (raw also "
      "needs --dims and --dtype)",
      path, fmt::join(names, ", ")));
}

namespace {

void check_axis_aligned(const LoadedVolume& v, const std::string& what) {
  static constexpr char kAxis[] = {'x', 'y', 'z'};
  for (int a = 0; a < 3; ++a) {
    const Vec3& d = v.axes[a];
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    int nonzero = 0;
    for (double c : d) nonzero += std::fabs(c) > 1e-6 * len ? 1 : 0;
    if (nonzero > 1) {
      throw std::invalid_argument(fmt::format(
          "{}: index axis {} maps to the oblique world vector ({},{},{}) (sform/qform or space "
          "directions): drc renders axis-aligned grids only; resample it onto an axis-aligned "
          "grid first (e.g. nibabel's resample_to_output or teem's unu resample)",
          what, kAxis[a], d[0], d[1], d[2]));
    }
  }
}

}  // namespace

LoadedVolume load_volume(const VolumeSource& source) {
  if (source.scene.empty() == source.file.empty()) {
    throw std::invalid_argument(
        "give exactly one of a scene (--scene) or a volume file (--volume)");
  }
  LoadedVolume out = source.scene.empty() ? load_file(source) : load_builtin(source);
  if (out.spacing_applies) {
    check_axis_aligned(out, fmt::format("{} '{}'", out.format, source.file));
  }
  if (source.spacing) {
    check_spacing(*source.spacing);
    if (out.spacing_applies && out.spacing != *source.spacing) {
      out.notes.push_back(fmt::format("--spacing {},{},{} replaces the file's {},{},{}",
                                      (*source.spacing)[0], (*source.spacing)[1],
                                      (*source.spacing)[2], out.spacing[0], out.spacing[1],
                                      out.spacing[2]));
    }
    out.spacing = *source.spacing;
    out.spacing_applies = true;
    for (int a = 0; a < 3; ++a) {
      out.axes[a] = {0, 0, 0};
      out.axes[a][a] = out.spacing[a];
    }
    if (out.scene && !(out.spacing[0] == 1 && out.spacing[1] == 1 && out.spacing[2] == 1)) {
      out.scene.reset();
      out.notes.push_back("--spacing stretches the scene: its analytic form is dropped");
    }
  }
  if (source.resample) {
    const Dims from = out.volume.dims();
    const Dims& to = *source.resample;
    out.volume = resample(out.volume, to, source.filter, source.max_bytes);
    if (out.scene) {
      out.scene = resample_scene(*out.scene, from, to);
      if (!out.scene) {
        out.notes.push_back(
            "resampled with different scales per axis: the analytic scene is dropped");
      }
    }
    for (int a = 0; a < 3; ++a) {
      const double r = static_cast<double>(from[a]) / static_cast<double>(to[a]);
      out.spacing[a] *= r;
      for (auto& c : out.axes[a]) c *= r;
    }
    out.notes.push_back(fmt::format("resampled {}x{}x{} to {}x{}x{} ({})", from[0], from[1],
                                    from[2], to[0], to[1], to[2], filter_name(source.filter)));
  }
  if (source.on_note) {
    for (const auto& n : out.notes) source.on_note(n);
  }
  return out;
}

}  // namespace drc
