// Image files: 8-bit PNG through libpng, one-channel PFM (rows stored bottom to top, as the format
// defines it), and montages. Every writer encodes in memory and writes through an AtomicFile
// (harness/io/atomic_file.hpp); encode_* give the bytes for a command's OutputSet.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/io/atomic_file.hpp"

namespace drc {

struct Image8 {
  int width = 0, height = 0, channels = 1;  // 1 = grey, 3 = RGB
  std::vector<std::uint8_t> pixels;         // row 0 at the top
};

std::string encode_png(const Image8& image);
/// The PNG writer under encode_png: `rows` top to bottom, bit_depth 8 (channels 1 or 3) or 16
/// (1 channel, big-endian samples as PNG stores them); a tEXt chunk `key: text` unless key is
/// empty.
std::string encode_png_rows(int width, int height, int channels, int bit_depth,
                            const std::vector<std::uint8_t>& rows, const std::string& key = "",
                            const std::string& text = "");
void write_png(const std::string& path, const Image8& image);
Image8 read_png(const std::string& path);  // grey or RGB 8-bit; for tests and tools

/// values row 0 at the top, `width * height` of them.
std::string encode_pfm(int width, int height, const std::vector<float>& values);
void write_pfm(const std::string& path, int width, int height, const std::vector<float>& values);
std::vector<float> read_pfm(const std::string& path, int& width, int& height);

/// Shade of a screen image as grey, background black.
Image8 shade_image(const ScreenImage& s);
/// The projection's image: the composited colour (RGB) for composite, else the grey shade.
Image8 projection_image(const ScreenImage& s);

/// Tiles images (same channel count) in a grid of `columns`, with a border of `gap` pixels.
Image8 montage(const std::vector<Image8>& images, int columns, int gap = 4);

/// write_file_atomic (atomic_file.hpp) under its older name.
void write_text_atomic(const std::string& path, const std::string& contents);

}  // namespace drc
