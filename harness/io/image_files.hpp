// Output images by extension: the format of every file drc render writes is its name's ending.
//
//   .png   8-bit grey/RGB for the shaded image; 16-bit grey for depth and value images (0 where
//          the pixel misses, hits mapped linearly onto 1..65535; the map is in a tEXt chunk
//          "drc:map" as "value = OFFSET + SCALE * (code - 1)")
//   .pfm   32-bit float (grey or RGB), rows bottom to top as the format defines
//   .exr   OpenEXR (when built with it): the shaded image as half R,G,B,A (A: hit mask, or the
//          accumulated opacity for composite) with float Z (depth, -1 where missed), N.X, N.Y,
//          N.Z (world normal) and value; a depth/value image as one float channel Y
//   .nrrd  float buffer (NRRD0004, raw little-endian; sizes W H, or 3 W H for colour)
//
// Any other ending is refused, naming the list, before anything is rendered. Encoders return the
// file's bytes; writers go through a temporary file and a rename.
#pragma once
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/io/image_io.hpp"

namespace drc {

enum class ImageFormat { png, pfm, exr, nrrd };

/// The format of an output path from its extension (case-insensitive). `what` names the option
/// in the message ("--out"). Throws std::invalid_argument for an unknown ending or for .exr in a
/// build without OpenEXR.
ImageFormat image_format_for(const std::string& path, const std::string& what);
const char* image_format_name(ImageFormat f);
/// "png, pfm, exr, nrrd" (exr only when built with OpenEXR).
std::string image_format_list();
bool have_openexr();

/// One float value per pixel, row 0 at the top; `miss` marks pixels without a value.
struct ScalarImage {
  int width = 0, height = 0;
  std::vector<float> values;
  float miss = -1.0f;
};

/// The file bytes of a shaded screen image (--out) in format f: `shaded` is what the PNG shows
/// (projection_image), `screen` the frame's buffers for the float formats.
std::string encode_screen_image(ImageFormat f, const Image8& shaded, const ScreenImage& screen,
                                bool colour);
/// The file bytes of a depth or value image (--depth, --ray-image).
std::string encode_scalar_image(ImageFormat f, const ScalarImage& image);

/// The shaded image over a background colour (each in [0, 1]): missed pixels get it; composite
/// images are blended, C + (1 - A) bg. A black background returns the image unchanged; any other
/// makes a grey image RGB.
Image8 with_background(const Image8& shaded, const ScreenImage& screen, const Vec3& background,
                       bool composite);

/// Writes `text` into the image's top-left corner (a 3x5 pixel font scaled by `scale`, white on a
/// dark box): montage tiles name their view. Characters outside [0-9a-z+-_.,=()/ ] show as '?'
/// boxes; upper case is drawn as lower case.
void draw_label(Image8& image, const std::string& text, int scale = 2);

/// Writes bytes to path through a temporary file and a rename.
void write_image_file(const std::string& path, const std::string& bytes);

/// 16-bit grey PNG (tests and tools): values row 0 at the top.
std::string encode_png16(int width, int height, const std::vector<std::uint16_t>& values,
                         const std::string& text_key = "", const std::string& text = "");
std::vector<std::uint16_t> read_png16(const std::string& path, int& width, int& height);

/// An OpenEXR file read back (tests): channel name -> values (row 0 at the top).
struct ExrImage {
  int width = 0, height = 0;
  std::vector<std::string> channels;
  std::vector<std::vector<float>> values;  // per channel, as float
  const std::vector<float>* channel(const std::string& name) const;
};
ExrImage read_exr(const std::string& path);

}  // namespace drc
