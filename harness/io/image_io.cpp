#include "harness/io/image_io.hpp"

#include <fmt/format.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace drc {

namespace {

void append_png_bytes(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), n);
}

void no_flush(png_structp) {}

}  // namespace

std::string encode_png_rows(int width, int height, int channels, int bit_depth,
                            const std::vector<std::uint8_t>& rows, const std::string& key,
                            const std::string& text) {
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng: out of memory");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng failed encoding an image");
  }
  png_set_write_fn(png, &out, append_png_bytes, no_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
               bit_depth, channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_text t{};
  std::string k = key, v = text;
  if (!key.empty()) {
    t.compression = PNG_TEXT_COMPRESSION_NONE;
    t.key = k.data();
    t.text = v.data();
    png_set_text(png, info, &t, 1);
  }
  png_write_info(png, info);
  const std::size_t stride =
      static_cast<std::size_t>(width) * static_cast<std::size_t>(channels * bit_depth / 8);
  for (int y = 0; y < height; ++y) {
    png_write_row(png, const_cast<png_bytep>(rows.data() + static_cast<std::size_t>(y) * stride));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

std::string encode_png(const Image8& image) {
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.pixels.size() != static_cast<std::size_t>(image.width) *
                                 static_cast<std::size_t>(image.height) *
                                 static_cast<std::size_t>(image.channels)) {
    throw std::invalid_argument("encode_png: the image is empty or its size does not match");
  }
  return encode_png_rows(image.width, image.height, image.channels, 8, image.pixels, "", "");
}

void write_png(const std::string& path, const Image8& image) {
  write_file_atomic(path, encode_png(image));
}

Image8 read_png(const std::string& path) {
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str())) {
    throw std::runtime_error(fmt::format("cannot read PNG '{}'", path));
  }
  Image8 out;
  const bool rgb = (img.format & PNG_FORMAT_FLAG_COLOR) != 0;
  img.format = rgb ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  out.width = static_cast<int>(img.width);
  out.height = static_cast<int>(img.height);
  out.channels = rgb ? 3 : 1;
  out.pixels.resize(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, out.pixels.data(), 0, nullptr)) {
    png_image_free(&img);
    throw std::runtime_error(fmt::format("cannot decode PNG '{}'", path));
  }
  return out;
}

std::string encode_pfm(int width, int height, const std::vector<float>& values) {
  if (width < 0 || height < 0 ||
      values.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    throw std::invalid_argument("write_pfm: size mismatch");
  }
  std::string out = fmt::format("Pf\n{} {}\n-1.0\n", width, height);  // negative scale: LE
  const std::size_t header = out.size();
  const std::size_t row = sizeof(float) * static_cast<std::size_t>(width);
  out.resize(header + row * static_cast<std::size_t>(height));
  for (int y = height - 1, k = 0; y >= 0; --y, ++k) {  // PFM stores the bottom row first
    std::memcpy(out.data() + header + row * static_cast<std::size_t>(k),
                values.data() + static_cast<std::size_t>(y) * width, row);
  }
  return out;
}

void write_pfm(const std::string& path, int width, int height, const std::vector<float>& values) {
  write_file_atomic(path, encode_pfm(width, height, values));
}

std::vector<float> read_pfm(const std::string& path, int& width, int& height) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("cannot read '{}'", path));
  std::string magic;
  double scale = 0;
  in >> magic >> width >> height >> scale;
  in.get();
  if (magic != "Pf" || width <= 0 || height <= 0 || scale >= 0) {
    throw std::runtime_error(fmt::format("'{}' is not a little-endian one-channel PFM", path));
  }
  std::vector<float> v(static_cast<std::size_t>(width) * height);
  for (int y = height - 1; y >= 0; --y) {
    in.read(reinterpret_cast<char*>(v.data() + static_cast<std::size_t>(y) * width),
            static_cast<std::streamsize>(sizeof(float) * width));
  }
  if (!in) throw std::runtime_error(fmt::format("'{}' is truncated", path));
  return v;
}

Image8 shade_image(const ScreenImage& s) {
  Image8 img{s.width, s.height, 1, std::vector<std::uint8_t>(s.shade.size())};
  for (std::size_t i = 0; i < s.shade.size(); ++i) {
    img.pixels[i] =
        static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(s.shade[i], 0.0f, 1.0f)));
  }
  return img;
}

Image8 projection_image(const ScreenImage& s) {
  if (s.rgb.empty()) return shade_image(s);
  Image8 img{s.width, s.height, 3, std::vector<std::uint8_t>(s.rgb.size())};
  for (std::size_t i = 0; i < s.rgb.size(); ++i) {
    img.pixels[i] =
        static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(s.rgb[i], 0.0f, 1.0f)));
  }
  return img;
}

Image8 montage(const std::vector<Image8>& images, int columns, int gap) {
  if (images.empty() || columns < 1) throw std::invalid_argument("montage: no images");
  int cw = 0, ch = 0;
  const int channels = images[0].channels;
  for (const Image8& im : images) {
    cw = std::max(cw, im.width);
    ch = std::max(ch, im.height);
    if (im.channels != channels) throw std::invalid_argument("montage: mixed channel counts");
  }
  const int rows = (static_cast<int>(images.size()) + columns - 1) / columns;
  Image8 out;
  out.channels = channels;
  out.width = columns * cw + (columns + 1) * gap;
  out.height = rows * ch + (rows + 1) * gap;
  out.pixels.assign(static_cast<std::size_t>(out.width) * out.height * channels, 40);
  for (std::size_t k = 0; k < images.size(); ++k) {
    const Image8& im = images[k];
    const int ox = gap + static_cast<int>(k % columns) * (cw + gap);
    const int oy = gap + static_cast<int>(k / columns) * (ch + gap);
    for (int y = 0; y < im.height; ++y) {
      std::memcpy(&out.pixels[(static_cast<std::size_t>(oy + y) * out.width + ox) * channels],
                  &im.pixels[static_cast<std::size_t>(y) * im.width * channels],
                  static_cast<std::size_t>(im.width) * channels);
    }
  }
  return out;
}

void write_text_atomic(const std::string& path, const std::string& contents) {
  write_file_atomic(path, contents);
}

}  // namespace drc
