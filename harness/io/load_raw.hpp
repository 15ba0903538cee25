// Raw volumes (x fastest, little-endian, no header) from memory, and the writer behind
// `drc convert`: Open SciVis names (name_XxYxZ_type.raw), no overwrite unless forced, written to a
// temporary file in the same directory and renamed into place, so no partial file ever appears.
// (Loading raw files from disk without a copy is load_raw() of volume.hpp.)
#pragma once
#include <string>

#include "harness/io/load_common.hpp"

namespace drc {

/// The bytes must be exactly dims * sizeof(type); the budget is checked before allocating.
Volume parse_raw(ByteSpan bytes, const Dims& dims, DType type, std::uint64_t max_bytes,
                 const std::string& what);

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
