// DICOM series (a directory of single-frame slices) through GDCM (Debian libgdcm-dev; built when
// found at configure time, like VolPack). The slices are sorted by Image Position (Patient)
// along the slice normal (gdcm::IPPSorter, which also checks that they share one orientation
// and a regular spacing); pixels go through the shared sample decoder with Rescale Slope and
// Intercept. Spacing: Pixel Spacing in-plane, the sorted positions' step across. Refused with
// one line: no DICOM file, several series, slices of different sizes or types, irregular or
// duplicate positions, multi-sample (colour) pixels, oblique orientation, the memory budget.
#pragma once
#include <cstdint>
#include <string>

#include "harness/io/volume_source.hpp"

namespace drc {

bool have_gdcm();
LoadedVolume load_dicom_series(const std::string& directory, std::uint64_t max_bytes);

/// Writes a volume as an MR DICOM series (one uint16 file per z slice, slice_NNN.dcm) with the
/// given spacing; for tests. Throws without GDCM.
void write_dicom_series(const std::string& directory, const Volume& volume, const Vec3& spacing);

}  // namespace drc
