// Where a frame's volume comes from: a built-in scene or generator made in code, or a file in one
// of the formats of formats_table() (raw, NRRD, NIfTI-1, PDB, XYZ), optionally resampled.
//
// One entry point, load_volume(), used by `drc render/montage/convert --volume FILE` and by the
// `drc run` configs. The format is --format when given, else the file's extension, else its
// content (magic bytes, then the shape of its text). Every loader checks the memory budget
// (max_bytes) before it allocates, and refuses bad input with one readable line.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "harness/core/volume.hpp"
#include "harness/io/resample.hpp"
#include "harness/scenes/scene.hpp"

namespace drc {

struct VolumeSource {
  std::string scene;           // built-in scene or generator name, or empty
  std::string file;            // volume file path, or empty
  std::string format;          // raw, nrrd, nifti, pdb, xyz; empty: detect
  Dims dims{0, 0, 0};          // scene dims, raw dims (0: from the file name), molecule grid dims
  std::optional<DType> dtype;  // raw only; from the file name when absent
  std::uint64_t seed = 1;
  std::uint64_t max_bytes = Volume::kDefaultMaxBytes;
  /// Named parameters of a generator or a molecule loader (`--param fill=0.2`). A name the
  /// source does not take is an error.
  std::map<std::string, std::string> params;
  std::optional<Dims> resample;  // resample the loaded volume to these dims
  /// Voxel size SX,SY,SZ in world units (--spacing): raw files have none; it replaces a file's.
  std::optional<Vec3> spacing;
  ResampleFilter filter = ResampleFilter::trilinear;
  /// Called with each note a loader makes (a type conversion, a default it chose). Unset: silent.
  std::function<void(const std::string&)> on_note;
  std::string describe() const;
};

struct LoadedVolume {
  Volume volume;
  std::optional<Scene> scene;  // analytic form of a built-in scene or a molecule, in voxel units
  std::string format;          // "scene", "generator", "raw", "nrrd", "nifti", "pdb", "xyz"
  Vec3 spacing{1, 1, 1};  // voxel size along x, y, z (file units: mm for NIfTI, Å for molecules)
  std::string spacing_unit;  // "mm", "Å", ... or empty when the file does not say
  /// Index axis i maps to world vector axes[i] (NRRD space directions, NIfTI sform/qform when
  /// present; spacing along the identity otherwise). load_volume refuses oblique axes (a vector
  /// with more than one non-zero component): drc renders axis-aligned grids, index axes kept.
  std::array<Vec3, 3> axes{Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
  /// Whether `spacing` is the grid's physical voxel size that the view applies (scanner formats,
  /// raw with --spacing). Scenes and molecules are voxelized by drc and rendered in voxel units
  /// (their analytic truth is in voxel units); their spacing is recorded only.
  bool spacing_applies = false;
  /// The spacing the view uses: `spacing` when it applies, else 1,1,1.
  Vec3 render_spacing() const { return spacing_applies ? spacing : Vec3{1, 1, 1}; }
  Vec3 origin{0, 0, 0};
  std::vector<std::string> notes;  // conversions and choices made, one line each
};

/// Throws std::invalid_argument / std::runtime_error with one readable line on any bad input.
LoadedVolume load_volume(const VolumeSource& source);

/// Format names accepted by --format, with their extensions and what they hold (`drc datasets`).
struct FormatInfo {
  const char* name;
  const char* extensions;
  const char* description;
};
const std::vector<FormatInfo>& formats_table();

/// The format of a file: `forced` if not empty (checked), else by extension, else by content.
/// Throws std::invalid_argument when none applies.
std::string detect_format(const std::string& path, const std::string& forced, bool raw_hints_given);

/// Parses "N" (cube) or "X,Y,Z" (also "XxYxZ"); throws std::invalid_argument otherwise.
Dims parse_dims(const std::string& s);
/// Parses "DX,DY,DZ" (integers).
IVec3 parse_direction(const std::string& s);
/// Parses "name=value" into params; throws on a missing '=' or a repeated name.
void parse_param(const std::string& s, std::map<std::string, std::string>& params);

}  // namespace drc
