#include "harness/io/image_files.hpp"

#include <fmt/format.h>
#include <png.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "harness/io/load_common.hpp"

#ifdef DRC_HAVE_OPENEXR
#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#endif

namespace drc {

namespace {

// --- PFM and NRRD ----------------------------------------------------------------------------

std::string encode_pfm_channels(int width, int height, int channels,
                                const std::vector<float>& values) {
  std::string out = fmt::format("{}\n{} {}\n-1.0\n", channels == 3 ? "PF" : "Pf", width, height);
  const std::size_t row = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  for (int y = height - 1; y >= 0; --y) {  // PFM stores the bottom row first
    const float* src = values.data() + static_cast<std::size_t>(y) * row;
    for (std::size_t i = 0; i < row; ++i) {
      const auto bits = std::bit_cast<std::uint32_t>(src[i]);
      const char le[4] = {static_cast<char>(bits & 0xff), static_cast<char>((bits >> 8) & 0xff),
                          static_cast<char>((bits >> 16) & 0xff),
                          static_cast<char>((bits >> 24) & 0xff)};
      out.append(le, 4);
    }
  }
  return out;
}

std::string encode_nrrd_float(int width, int height, int channels, const std::vector<float>& values,
                              const std::string& content) {
  std::string out = "NRRD0004\n# drc image (row 0 at the top)\ntype: float\n";
  out += channels == 1 ? fmt::format("dimension: 2\nsizes: {} {}\n", width, height)
                       : fmt::format("dimension: 3\nsizes: {} {} {}\n", channels, width, height);
  out += fmt::format("content: {}\nendian: little\nencoding: raw\n\n", content);
  for (float v : values) {
    const auto bits = std::bit_cast<std::uint32_t>(v);
    const char le[4] = {static_cast<char>(bits & 0xff), static_cast<char>((bits >> 8) & 0xff),
                        static_cast<char>((bits >> 16) & 0xff),
                        static_cast<char>((bits >> 24) & 0xff)};
    out.append(le, 4);
  }
  return out;
}

// The screen image as floats: grey shade, or RGB for colour images.
std::vector<float> shaded_floats(const ScreenImage& s, bool colour) {
  if (colour && !s.rgb.empty()) return s.rgb;
  return s.shade;
}

// --- OpenEXR ---------------------------------------------------------------------------------

#ifdef DRC_HAVE_OPENEXR
class StringOStream : public Imf::OStream {
 public:
  StringOStream() : Imf::OStream("memory") {}
  void write(const char c[], int n) override {
    if (pos_ + static_cast<std::size_t>(n) > data_.size()) data_.resize(pos_ + n);
    std::memcpy(data_.data() + pos_, c, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
  }
  std::uint64_t tellp() override { return pos_; }
  void seekp(std::uint64_t pos) override { pos_ = static_cast<std::size_t>(pos); }
  std::string take() { return std::move(data_); }

 private:
  std::string data_;
  std::size_t pos_ = 0;
};

struct ExrChannel {
  std::string name;
  bool is_half;
  std::vector<float> values;  // width * height, row 0 at the top
};

std::string encode_exr(int width, int height, std::vector<ExrChannel>& channels) {
  Imf::Header header(width, height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.insert("software", Imf::StringAttribute("drc"));
  for (const ExrChannel& c : channels) {
    header.channels().insert(c.name, Imf::Channel(c.is_half ? Imf::HALF : Imf::FLOAT));
  }
  std::vector<std::vector<Imath::half>> halves(channels.size());
  Imf::FrameBuffer fb;
  for (std::size_t i = 0; i < channels.size(); ++i) {
    ExrChannel& c = channels[i];
    if (c.is_half) {
      halves[i].resize(c.values.size());
      for (std::size_t k = 0; k < c.values.size(); ++k) halves[i][k] = Imath::half(c.values[k]);
      fb.insert(c.name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves[i].data()),
                                   sizeof(Imath::half),
                                   sizeof(Imath::half) * static_cast<std::size_t>(width)));
    } else {
      fb.insert(c.name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(c.values.data()),
                                   sizeof(float), sizeof(float) * static_cast<std::size_t>(width)));
    }
  }
  StringOStream stream;
  {
    Imf::OutputFile file(stream, header);
    file.setFrameBuffer(fb);
    file.writePixels(height);
  }
  return stream.take();
}
#endif

}  // namespace

bool have_openexr() {
#ifdef DRC_HAVE_OPENEXR
  return true;
#else
  return false;
#endif
}

std::string image_format_list() {
  return have_openexr() ? "png, pfm, exr, nrrd" : "png, pfm, nrrd (exr: build with OpenEXR)";
}

const char* image_format_name(ImageFormat f) {
  switch (f) {
    case ImageFormat::png:
      return "png";
    case ImageFormat::pfm:
      return "pfm";
    case ImageFormat::exr:
      return "exr";
    case ImageFormat::nrrd:
      return "nrrd";
  }
  return "?";
}

ImageFormat image_format_for(const std::string& path, const std::string& what) {
  const std::string ext = lower_ascii(std::filesystem::path(path).extension().string());
  if (ext == ".png") return ImageFormat::png;
  if (ext == ".pfm") return ImageFormat::pfm;
  if (ext == ".nrrd") return ImageFormat::nrrd;
  if (ext == ".exr") {
    if (!have_openexr()) {
      throw std::invalid_argument(fmt::format(
          "{} '{}': this drc was built without OpenEXR (apt-get install libopenexr-dev and "
          "reconfigure); formats: {}",
          what, path, image_format_list()));
    }
    return ImageFormat::exr;
  }
  throw std::invalid_argument(
      fmt::format("{} '{}': unknown image format '{}': the file's extension picks it, one of {}",
                  what, path, ext.empty() ? "(none)" : ext, image_format_list()));
}

std::string encode_png16(int width, int height, const std::vector<std::uint16_t>& values,
                         const std::string& text_key, const std::string& text) {
  std::vector<std::uint8_t> rows(values.size() * 2);
  for (std::size_t i = 0; i < values.size(); ++i) {
    rows[2 * i] = static_cast<std::uint8_t>(values[i] >> 8);  // PNG is big-endian
    rows[2 * i + 1] = static_cast<std::uint8_t>(values[i] & 0xff);
  }
  return encode_png_rows(width, height, 1, 16, rows, text_key, text);
}

std::string encode_screen_image(ImageFormat f, const Image8& shaded, const ScreenImage& screen,
                                bool colour) {
  const int w = screen.width, h = screen.height;
  const int channels = colour && !screen.rgb.empty() ? 3 : 1;
  switch (f) {
    case ImageFormat::png:
      return encode_png_rows(shaded.width, shaded.height, shaded.channels, 8, shaded.pixels, "",
                             "");
    case ImageFormat::pfm:
      return encode_pfm_channels(w, h, channels, shaded_floats(screen, colour));
    case ImageFormat::nrrd:
      return encode_nrrd_float(w, h, channels, shaded_floats(screen, colour), "drc shaded image");
    case ImageFormat::exr: {
#ifdef DRC_HAVE_OPENEXR
      const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
      std::vector<ExrChannel> ch;
      ch.push_back({"R", true, std::vector<float>(n)});
      ch.push_back({"G", true, std::vector<float>(n)});
      ch.push_back({"B", true, std::vector<float>(n)});
      ch.push_back({"A", true, std::vector<float>(n)});
      ch.push_back({"Z", false, std::vector<float>(n)});
      ch.push_back({"N.X", false, std::vector<float>(n)});
      ch.push_back({"N.Y", false, std::vector<float>(n)});
      ch.push_back({"N.Z", false, std::vector<float>(n)});
      ch.push_back({"value", false, std::vector<float>(n)});
      for (std::size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 3; ++a) {
          ch[a].values[i] = channels == 3 ? screen.rgb[3 * i + a] : screen.shade[i];
        }
        ch[3].values[i] = colour ? screen.shade[i] : (screen.hit[i] ? 1.0f : 0.0f);
        ch[4].values[i] = screen.hit[i] ? screen.depth[i] : -1.0f;
        for (int a = 0; a < 3; ++a) {
          ch[5 + a].values[i] =
              screen.hit[i] && !screen.normal.empty() ? screen.normal[3 * i + a] : 0.0f;
        }
        ch[8].values[i] = screen.value[i];
      }
      return encode_exr(w, h, ch);
#else
      throw std::invalid_argument("built without OpenEXR");
#endif
    }
  }
  return {};
}

std::string encode_scalar_image(ImageFormat f, const ScalarImage& img) {
  switch (f) {
    case ImageFormat::png: {
      // Hits onto 1..65535 linearly, 0 where missed; the map goes into the file.
      float lo = 0, hi = 0;
      bool any = false;
      for (float v : img.values) {
        if (v == img.miss || !std::isfinite(v)) continue;
        lo = any ? std::min(lo, v) : v;
        hi = any ? std::max(hi, v) : v;
        any = true;
      }
      const double scale = hi > lo ? (static_cast<double>(hi) - lo) / 65534.0 : 1.0;
      std::vector<std::uint16_t> codes(img.values.size(), 0);
      for (std::size_t i = 0; i < codes.size(); ++i) {
        const float v = img.values[i];
        if (v == img.miss || !std::isfinite(v)) continue;
        codes[i] = static_cast<std::uint16_t>(1 + std::lround((v - lo) / scale));
      }
      return encode_png16(img.width, img.height, codes, "drc:map",
                          fmt::format("value = {} + {} * (code - 1); code 0: no value", lo, scale));
    }
    case ImageFormat::pfm:
      return encode_pfm_channels(img.width, img.height, 1, img.values);
    case ImageFormat::nrrd:
      return encode_nrrd_float(img.width, img.height, 1, img.values, "drc value image");
    case ImageFormat::exr: {
#ifdef DRC_HAVE_OPENEXR
      std::vector<ExrChannel> ch{{"Y", false, img.values}};
      return encode_exr(img.width, img.height, ch);
#else
      throw std::invalid_argument("built without OpenEXR");
#endif
    }
  }
  return {};
}

Image8 with_background(const Image8& shaded, const ScreenImage& screen, const Vec3& bg,
                       bool composite) {
  if (bg[0] == 0 && bg[1] == 0 && bg[2] == 0) return shaded;
  Image8 out{shaded.width, shaded.height, 3, {}};
  const std::size_t n = static_cast<std::size_t>(shaded.width) * shaded.height;
  out.pixels.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const std::uint8_t src = shaded.pixels[shaded.channels == 3 ? 3 * i + a : i];
      const double b = 255.0 * bg[a];
      double v = src;
      if (composite) {
        v = src + (1.0 - std::clamp(static_cast<double>(screen.shade[i]), 0.0, 1.0)) * b;
      } else if (!screen.hit[i]) {
        v = b;
      }
      out.pixels[3 * i + a] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
    }
  }
  return out;
}

namespace {

// 3 x 5 glyphs, rows top to bottom, '#' set.
const char* glyph(char c) {
  struct Glyph {
    char c;
    const char* rows;
  };
  static const Glyph kFont[] = {
      {'0', "####.##.##.####"}, {'1', ".#.##..#..#.###"}, {'2', "###..#####..###"},
      {'3', "###..####..####"}, {'4', "#.##.####..#..#"}, {'5', "####..###..####"},
      {'6', "####..####.####"}, {'7', "###..#..#..#..#"}, {'8', "####.#####.####"},
      {'9', "####.####..####"}, {'a', ".#.#.#####.##.#"}, {'b', "##.#.###.#.###."},
      {'c', "####..#..#..###"}, {'d', "##.#.##.##.###."}, {'e', "####..##.#..###"},
      {'f', "####..##.#..#.."}, {'g', "####..#.##.####"}, {'h', "#.##.#####.##.#"},
      {'i', "###.#..#..#.###"}, {'j', "..#..#..##.####"}, {'k', "#.##.###.#.##.#"},
      {'l', "#..#..#..#..###"}, {'m', "#.########.##.#"}, {'n', "##.#.##.##.##.#"},
      {'o', "####.##.##.####"}, {'p', "####.#####..#.."}, {'q', "####.##.####..#"},
      {'r', "##.#.###.#.##.#"}, {'s', "####..###..####"}, {'t', "###.#..#..#..#."},
      {'u', "#.##.##.##.####"}, {'v', "#.##.##.##.#.#."}, {'w', "#.##.########.#"},
      {'x', "#.##.#.#.#.##.#"}, {'y', "#.##.#.#..#..#."}, {'z', "###..#.#.#..###"},
      {'+', "....#.###.#...."}, {'-', "......###......"}, {'_', "............###"},
      {'.', ".............#."}, {',', "..........#.#.."}, {'=', "...###...###..."},
      {'(', ".#.#..#..#...#."}, {')', ".#...#..#..#.#."}, {'/', "..#..#.#.#..#.."},
      {' ', "..............."}};
  for (const Glyph& g : kFont) {
    if (g.c == c) return g.rows;
  }
  return "####.##.##.####";  // unknown: a box
}

}  // namespace

void draw_label(Image8& image, const std::string& text, int scale) {
  if (text.empty() || scale < 1) return;
  const int advance = 4 * scale, pad = scale;
  const int box_w = std::min(image.width, static_cast<int>(text.size()) * advance + pad);
  const int box_h = std::min(image.height, 5 * scale + 2 * pad);
  auto set = [&](int x, int y, std::uint8_t v) {
    if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
    for (int ch = 0; ch < image.channels; ++ch) {
      image.pixels[(static_cast<std::size_t>(y) * image.width + x) * image.channels + ch] = v;
    }
  };
  for (int y = 0; y < box_h; ++y)
    for (int x = 0; x < box_w; ++x) set(x, y, 16);
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(text[k])));
    const char* rows = glyph(c);
    const std::size_t len = std::strlen(rows);
    for (int gy = 0; gy < 5; ++gy)
      for (int gx = 0; gx < 3; ++gx) {
        const std::size_t bit = static_cast<std::size_t>(gy) * 3 + static_cast<std::size_t>(gx);
        if (bit >= len || rows[bit] != '#') continue;
        for (int sy = 0; sy < scale; ++sy)
          for (int sx = 0; sx < scale; ++sx)
            set(pad + static_cast<int>(k) * advance + gx * scale + sx, pad + gy * scale + sy, 235);
      }
  }
}

void write_image_file(const std::string& path, const std::string& bytes) {
  write_file_atomic(path, bytes);
}

std::vector<std::uint16_t> read_png16(const std::string& path, int& width, int& height) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw std::runtime_error(fmt::format("cannot open '{}'", path));
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error("libpng: out of memory");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error(fmt::format("'{}' is not a readable PNG", path));
  }
  png_init_io(png, f.get());
  png_read_info(png, info);
  width = static_cast<int>(png_get_image_width(png, info));
  height = static_cast<int>(png_get_image_height(png, info));
  if (png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error(fmt::format("'{}' is not a 16-bit grey PNG", path));
  }
  std::vector<std::uint8_t> row(static_cast<std::size_t>(width) * 2);
  std::vector<std::uint16_t> out;
  out.reserve(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) {
    png_read_row(png, row.data(), nullptr);
    for (int x = 0; x < width; ++x) {
      out.push_back(static_cast<std::uint16_t>(row[2 * x] << 8 | row[2 * x + 1]));
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

const std::vector<float>* ExrImage::channel(const std::string& name) const {
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (channels[i] == name) return &values[i];
  }
  return nullptr;
}

ExrImage read_exr(const std::string& path) {
#ifdef DRC_HAVE_OPENEXR
  ExrImage out;
  Imf::InputFile file(path.c_str());
  const Imath::Box2i dw = file.header().dataWindow();
  out.width = dw.max.x - dw.min.x + 1;
  out.height = dw.max.y - dw.min.y + 1;
  const std::size_t n = static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height);
  Imf::FrameBuffer fb;
  for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
    out.channels.push_back(it.name());
  }
  out.values.assign(out.channels.size(), std::vector<float>(n));
  for (std::size_t i = 0; i < out.channels.size(); ++i) {
    char* base = reinterpret_cast<char*>(out.values[i].data()) -
                 (static_cast<std::ptrdiff_t>(dw.min.x) +
                  static_cast<std::ptrdiff_t>(dw.min.y) * out.width) *
                     static_cast<std::ptrdiff_t>(sizeof(float));
    fb.insert(out.channels[i], Imf::Slice(Imf::FLOAT, base, sizeof(float),
                                          sizeof(float) * static_cast<std::size_t>(out.width)));
  }
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return out;
#else
  throw std::runtime_error(fmt::format("cannot read '{}': built without OpenEXR", path));
#endif
}

}  // namespace drc
