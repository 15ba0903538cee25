// Raw volumes (x fastest, little-endian, no header) from memory, and the writer behind
// `drc convert`: Open SciVis names (name_XxYxZ_type.raw), no overwrite unless forced, written to a
// temporary file in the same directory and renamed into place, so no partial file ever appears.
#pragma once
#include <string>

#include "harness/io/load_common.hpp"

namespace drc {

/// The bytes must be exactly dims * sizeof(type); the budget is checked before allocating.
Volume parse_raw(ByteSpan bytes, const Dims& dims, DType type, std::uint64_t max_bytes,
                 const std::string& what);

/// Loads a raw file (x fastest, little-endian) straight into the volume: the file's size must be
/// dims * sizeof(type), checked (with the budget) before allocating; a FIFO or device is refused.
Volume load_raw(const std::string& path, const Dims& dims, DType type,
                std::uint64_t max_bytes = Volume::kDefaultMaxBytes);

/// "stem_XxYxZ_type.raw" for the volume.
std::string open_scivis_name(const std::string& stem, const Volume& v);

/// The path `drc convert` writes for a requested OUT: OUT itself when its name already follows
/// the convention (checked against the volume: dims and type must agree), OUT with the dims and
/// type inserted before ".raw" otherwise, or DIR/<stem>_XxYxZ_type.raw when OUT is a directory.
/// Throws std::invalid_argument on a name that contradicts the volume or does not end in .raw.
std::string raw_output_path(const std::string& out, const std::string& input_stem, const Volume& v);

/// Writes through a temporary file and a rename; refuses an existing path unless `force`.
void write_raw_file(const Volume& v, const std::string& path, bool force);

}  // namespace drc
