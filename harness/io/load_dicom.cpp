#include "harness/io/load_dicom.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "harness/io/load_common.hpp"

#ifdef DRC_HAVE_GDCM
#include <gdcmAttribute.h>
#include <gdcmDirectory.h>
#include <gdcmIPPSorter.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmMediaStorage.h>
#include <gdcmUIDGenerator.h>
#endif

namespace drc {

bool have_gdcm() {
#ifdef DRC_HAVE_GDCM
  return true;
#else
  return false;
#endif
}

#ifdef DRC_HAVE_GDCM
namespace {

SampleType sample_type(const gdcm::PixelFormat& pf, const std::string& what) {
  if (pf.GetSamplesPerPixel() != 1) {
    throw LoadError(fmt::format("{}: {} samples per pixel; only grey (one sample) slices", what,
                                pf.GetSamplesPerPixel()));
  }
  switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8:
      return SampleType::u8;
    case gdcm::PixelFormat::INT8:
      return SampleType::i8;
    case gdcm::PixelFormat::UINT16:
      return SampleType::u16;
    case gdcm::PixelFormat::INT16:
      return SampleType::i16;
    case gdcm::PixelFormat::UINT32:
      return SampleType::u32;
    case gdcm::PixelFormat::INT32:
      return SampleType::i32;
    case gdcm::PixelFormat::FLOAT32:
      return SampleType::f32;
    case gdcm::PixelFormat::FLOAT64:
      return SampleType::f64;
    default:
      throw LoadError(
          fmt::format("{}: unsupported pixel type {}", what, pf.GetScalarTypeAsString()));
  }
}

}  // namespace
#endif

LoadedVolume load_dicom_series(const std::string& directory, std::uint64_t max_bytes) {
  const std::string what = fmt::format("dicom series '{}'", directory);
#ifndef DRC_HAVE_GDCM
  (void)max_bytes;
  throw std::invalid_argument(fmt::format(
      "{}: this drc was built without GDCM (apt-get install libgdcm-dev and reconfigure)", what));
#else
  gdcm::Directory dir;
  dir.Load(directory, false);
  std::vector<std::string> files;
  for (const auto& f : dir.GetFilenames()) {
    if (std::filesystem::is_regular_file(f)) files.push_back(f);
  }
  if (files.empty()) throw LoadError(fmt::format("{}: the directory has no files", what));
  if (files.size() > 100000) throw LoadError(fmt::format("{}: more than 100000 files", what));
  std::sort(files.begin(), files.end());
  // One series only: the Series Instance UID of every slice must agree.
  std::vector<std::string> sorted = files;
  double z_spacing = 1.0;
  if (files.size() > 1) {
    gdcm::IPPSorter sorter;
    sorter.SetComputeZSpacing(true);
    sorter.SetZSpacingTolerance(1e-3);
    if (!sorter.Sort(files)) {
      throw LoadError(fmt::format(
          "{}: the {} files are not one sortable series (non-DICOM files, several series or "
          "orientations, or duplicate slice positions)",
          what, files.size()));
    }
    sorted = sorter.GetFilenames();
    // IPPSorter leaves out the files it cannot place (a stray non-DICOM file, a slice without a
    // position): every file of the directory must be a slice, or the series is refused.
    if (sorted.size() != files.size()) {
      throw LoadError(fmt::format(
          "{}: {} of the {} files are not slices of the series (non-DICOM files or slices "
          "without an image position)",
          what, files.size() - sorted.size(), files.size()));
    }
    z_spacing = sorter.GetZSpacing();
    if (!(z_spacing > 0)) {
      throw LoadError(fmt::format("{}: the slice positions are not regularly spaced", what));
    }
  }
  LoadedVolume out;
  out.format = "dicom";
  Dims dims{0, 0, static_cast<std::int64_t>(sorted.size())};
  SampleLayout layout;
  Bytes data;
  std::uint64_t slice_bytes = 0;
  std::string series;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    gdcm::ImageReader reader;
    reader.SetFileName(sorted[k].c_str());
    if (!reader.Read()) {
      throw LoadError(fmt::format("{}: '{}' is not a readable DICOM image", what,
                                  std::filesystem::path(sorted[k]).filename().string()));
    }
    const gdcm::Image& img = reader.GetImage();
    const std::string name = std::filesystem::path(sorted[k]).filename().string();
    const unsigned int* d = img.GetDimensions();
    const bool multi = img.GetNumberOfDimensions() > 2 && d[2] > 1;
    if (multi) {
      throw LoadError(
          fmt::format("{}: '{}' is a multi-frame image; give single-frame slices", what, name));
    }
    const SampleType t = sample_type(img.GetPixelFormat(), fmt::format("{} '{}'", what, name));
    gdcm::Attribute<0x0020, 0x000e> uid;
    uid.SetFromDataSet(reader.GetFile().GetDataSet());
    const std::string this_series(uid.GetValue());
    if (k == 0) {
      dims[0] = d[0];
      dims[1] = d[1];
      layout.type = t;
      layout.big_endian = false;  // GDCM hands out native little-endian samples
      layout.slope = img.GetSlope();
      layout.inter = img.GetIntercept();
      series = this_series;
      check_budget(dims, sample_size(t), max_bytes, what);
      slice_bytes = static_cast<std::uint64_t>(dims[0] * dims[1]) * sample_size(t);
      data.resize(slice_bytes * sorted.size());
      out.spacing = {img.GetSpacing(0), img.GetSpacing(1), z_spacing};
      const double* cosines = img.GetDirectionCosines();
      const Vec3 row{cosines[0], cosines[1], cosines[2]}, col{cosines[3], cosines[4], cosines[5]};
      const Vec3 normal{row[1] * col[2] - row[2] * col[1], row[2] * col[0] - row[0] * col[2],
                        row[0] * col[1] - row[1] * col[0]};
      for (int a = 0; a < 3; ++a) {
        out.axes[0][a] = row[a] * out.spacing[0];
        out.axes[1][a] = col[a] * out.spacing[1];
        out.axes[2][a] = normal[a] * out.spacing[2];
        out.origin[a] = img.GetOrigin(a);
      }
      out.spacing_unit = "mm";
    } else if (dims[0] != d[0] || dims[1] != d[1] || t != layout.type ||
               img.GetSlope() != layout.slope || img.GetIntercept() != layout.inter) {
      throw LoadError(fmt::format(
          "{}: slice '{}' differs from the first in size, pixel type or rescaling", what, name));
    } else if (this_series != series) {
      throw LoadError(fmt::format("{}: slice '{}' belongs to another series", what, name));
    }
    if (img.GetBufferLength() != slice_bytes) {
      throw LoadError(fmt::format("{}: slice '{}' holds {} bytes, expected {}", what, name,
                                  img.GetBufferLength(), slice_bytes));
    }
    if (!img.GetBuffer(reinterpret_cast<char*>(data.data() + k * slice_bytes))) {
      throw LoadError(fmt::format("{}: cannot decode the pixels of '{}'", what, name));
    }
  }
  for (double s : out.spacing) {
    if (!(s > 0) || !std::isfinite(s)) {
      throw LoadError(fmt::format("{}: bad voxel spacing {},{},{}", what, out.spacing[0],
                                  out.spacing[1], out.spacing[2]));
    }
  }
  // GDCM's rows are y: x fastest within a slice, slices along z, as drc stores volumes.
  out.volume = decode_samples(data, dims, layout, max_bytes, out.notes, what);
  out.notes.push_back(fmt::format("dicom: {} slices of {}x{}, spacing {},{},{} mm", dims[2],
                                  dims[0], dims[1], out.spacing[0], out.spacing[1],
                                  out.spacing[2]));
  return out;
#endif
}

void write_dicom_series(const std::string& directory, const Volume& volume, const Vec3& spacing) {
#ifndef DRC_HAVE_GDCM
  (void)volume;
  (void)spacing;
  throw std::invalid_argument(fmt::format("cannot write '{}': built without GDCM", directory));
#else
  std::filesystem::create_directories(directory);
  const Dims& n = volume.dims();
  gdcm::UIDGenerator uids;
  const std::string study = uids.Generate(), series = uids.Generate(), frame = uids.Generate();
  for (std::int64_t z = 0; z < n[2]; ++z) {
    gdcm::ImageWriter w;
    gdcm::Image& im = w.GetImage();
    im.SetNumberOfDimensions(2);
    im.SetDimension(0, static_cast<unsigned int>(n[0]));
    im.SetDimension(1, static_cast<unsigned int>(n[1]));
    im.SetPixelFormat(gdcm::PixelFormat::UINT16);
    im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    im.SetSpacing(0, spacing[0]);
    im.SetSpacing(1, spacing[1]);
    im.SetSpacing(2, spacing[2]);
    im.SetOrigin(0, 0.0);
    im.SetOrigin(1, 0.0);
    im.SetOrigin(2, spacing[2] * static_cast<double>(z));
    const double cosines[6] = {1, 0, 0, 0, 1, 0};
    im.SetDirectionCosines(cosines);
    std::vector<std::uint16_t> pixels(static_cast<std::size_t>(n[0] * n[1]));
    for (std::int64_t y = 0; y < n[1]; ++y)
      for (std::int64_t x = 0; x < n[0]; ++x)
        pixels[static_cast<std::size_t>(x + n[0] * y)] =
            static_cast<std::uint16_t>(volume.value({x, y, z}));
    gdcm::DataElement pixel(gdcm::Tag(0x7fe0, 0x0010));
    pixel.SetByteValue(reinterpret_cast<const char*>(pixels.data()),
                       static_cast<std::uint32_t>(pixels.size() * 2));
    im.SetDataElement(pixel);
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    const char* ms = gdcm::MediaStorage::GetMSString(gdcm::MediaStorage::MRImageStorage);
    gdcm::DataElement sop(gdcm::Tag(0x0008, 0x0016));
    sop.SetByteValue(ms, static_cast<std::uint32_t>(std::strlen(ms)));
    sop.SetVR(gdcm::Attribute<0x0008, 0x0016>::GetVR());
    ds.Insert(sop);
    auto put_uid = [&](const gdcm::Tag& tag, const std::string& value) {
      gdcm::DataElement e(tag);
      std::string v = value;
      if (v.size() % 2) v.push_back('\0');
      e.SetByteValue(v.data(), static_cast<std::uint32_t>(v.size()));
      e.SetVR(gdcm::VR::UI);
      ds.Replace(e);
    };
    put_uid(gdcm::Tag(0x0020, 0x000d), study);
    put_uid(gdcm::Tag(0x0020, 0x000e), series);
    put_uid(gdcm::Tag(0x0020, 0x0052), frame);
    const std::string path =
        (std::filesystem::path(directory) / fmt::format("slice_{:03d}.dcm", z)).string();
    w.SetFileName(path.c_str());
    if (!w.Write()) throw std::runtime_error(fmt::format("GDCM could not write '{}'", path));
  }
#endif
}

}  // namespace drc
