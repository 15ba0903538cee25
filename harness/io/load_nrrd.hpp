// NRRD (teem's "nearly raw raster data", format versions NRRD0001-NRRD0005).
//
// Supported: attached data (after the header's blank line) and detached headers (`data file:` one
// file, relative to the header); encodings raw, gzip (gz), text (txt, ascii) and hex; every
// scalar type the format names (int8 ... uint64, float, double: see decode_samples for how they
// map to uint8/uint16/float32); `endian`; `line skip` and `byte skip` (-1 for raw: the data are
// the file's last bytes); `dimension` 1-16 whose axes beyond the first of size > 1 are size 1;
// `spacings`, `space directions` and `space origin` recorded in LoadedVolume.
// Refused, with a clear message: bzip2 encoding, "block" type, `data file: LIST` and the
// formatted multi-file form, more than three axes of size > 1, missing required fields, sizes
// whose product overflows or passes the memory budget, data shorter or longer than the sizes.
// An own parser rather than teem's (libteem-dev): nrrdLoad reads from a path and allocates the
// data from the header's sizes before a caller can bound it, and the loaders need a reader over a
// byte span whose size was bounded first (the memory budget, the gzip bound and the fuzz target of
// tests/fuzz), as the NIfTI reader does for niftilib.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "harness/io/load_common.hpp"
#include "harness/io/volume_source.hpp"

namespace drc {

struct NrrdHeader {
  int version = 0;
  SampleType type = SampleType::u8;
  std::vector<std::int64_t> sizes;
  std::string encoding;  // raw, gzip, text, hex (canonical names)
  bool big_endian = false;
  std::vector<double> spacings;                 // per axis; NaN where not given
  std::vector<std::optional<Vec3>> directions;  // per axis; nullopt for "none"
  std::optional<Vec3> origin;
  std::string space;      // e.g. right-anterior-superior
  std::string data_file;  // empty: attached
  std::int64_t line_skip = 0, byte_skip = 0;
  std::size_t data_offset = 0;       // attached: first byte after the blank line
  std::vector<std::string> ignored;  // fields read but not used
};

/// Parses the header only. Throws LoadError naming `what` on a malformed or unsupported header.
NrrdHeader parse_nrrd_header(ByteSpan bytes, const std::string& what);

/// The most bytes a NRRD file starting with `head` (its first 64 KiB) may hold by what its header
/// declares: the header and the encoded data (raw: exactly; gzip: what a stream of the declared
/// bytes may take; hex, text: a generous bound), the header alone when the data are detached, or
/// max_bytes where nothing bounds it (byte skip -1, line skip, a header longer than the head).
/// Throws LoadError as parse_nrrd would on a bad header.
std::uint64_t nrrd_file_bound(ByteSpan head, const std::string& what, std::uint64_t max_bytes);

/// Parses a whole NRRD file held in memory (detached data through opt.read_companion).
LoadedVolume parse_nrrd(ByteSpan bytes, const LoadOptions& opt);

}  // namespace drc
