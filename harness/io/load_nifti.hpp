// NIfTI-1 (.nii, .nii.gz; the .hdr/.img pair through LoadOptions::read_companion), read against
// the standard's 348-byte header (nifti1.h of the NIfTI DFWG). Debian's niftilib reads only from
// files through its own znzlib, allocates the image from the header's dims before a caller can
// apply a memory budget, and reports errors on stderr; a reader over a byte span was needed for the
// budget and the fuzz target, so this one is written against the header layout instead.
//
// Supported: both byte orders (detected by sizeof_hdr == 348), magic "n+1" (data at vox_offset)
// and "ni1" (data in the .img), datatypes uint8, int8, int16, uint16, int32, uint32, int64,
// uint64, float32, float64 (see decode_samples for how they map), scl_slope/scl_inter, dim[0] up
// to 7 when the dims past the third are 1, pixdim[1..3] as spacing with xyzt_units, the sform (or
// else the qform) recorded as axes and origin. Refused: NIfTI-2 and ANALYZE 7.5 headers, complex
// and RGB datatypes, bitpix that contradicts the datatype, a vox_offset outside the file, data
// shorter or longer than the dims, sizes past the memory budget.
#pragma once
#include "harness/io/load_common.hpp"
#include "harness/io/volume_source.hpp"

namespace drc {

/// The most bytes a NIfTI-1 file starting with `head` (its first bytes, at least the header or
/// the first bytes of its gzip stream) may hold by what its header declares: vox_offset plus the
/// data (a .nii), the header with extensions (a .hdr), or the most a gzip stream of that takes.
/// Throws LoadError as parse_nifti would on a bad header.
std::uint64_t nifti_file_bound(ByteSpan head, const std::string& what, std::uint64_t max_bytes);

/// Parses a whole NIfTI-1 file held in memory, gzip-compressed or not. A gzip stream is inflated
/// only as far as its header declares (a bomb stops at the declared size).
LoadedVolume parse_nifti(ByteSpan bytes, const LoadOptions& opt);

}  // namespace drc
