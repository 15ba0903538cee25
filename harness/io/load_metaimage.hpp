// MetaImage (ITK's .mha with attached data, .mhd with a detached data file), an own parser with
// the NRRD loader's strictness (the canonical reader is ITK's MetaIO, not packaged for Debian on
// its own; a few hundred lines of header parsing do not justify ITK).
//
// Supported: "Key = Value" header lines up to ElementDataFile (the last field); NDims 2 or 3;
// DimSize; ElementType MET_CHAR/UCHAR/SHORT/USHORT/INT/UINT/LONG_LONG/ULONG_LONG/FLOAT/DOUBLE;
// ElementSpacing (or ElementSize); BinaryDataByteOrderMSB / ElementByteOrderMSB; CompressedData
// (zlib) with an optional CompressedDataSize; HeaderSize (bytes skipped before the data, -1: the
// data are the last bytes); TransformMatrix (axis-aligned only, checked by load_volume), Offset /
// Position / Origin; ElementDataFile LOCAL or one file relative to the header.
// Refused with a clear message: ASCII voxels (BinaryData = False), more than one channel, NDims
// other than 2 or 3, ElementDataFile LIST or a file pattern, missing or repeated required fields,
// sizes that overflow or pass the memory budget, data shorter or longer than DimSize.
#pragma once
#include "harness/io/load_common.hpp"
#include "harness/io/volume_source.hpp"

namespace drc {

/// Parses a whole MetaImage file held in memory (detached data through opt.read_companion).
LoadedVolume parse_metaimage(ByteSpan bytes, const LoadOptions& opt);

}  // namespace drc
