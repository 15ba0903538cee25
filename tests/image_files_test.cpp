// Output images by extension (issue 18): the format table, OpenEXR written and read back channel
// by channel, the 16-bit PNG of a depth image and its map, NRRD/PFM float buffers; camera files
// round-trip exactly and refuse bad input with the JSON path.
#include "harness/io/image_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "harness/io/camera_file.hpp"
#include "harness/render/render.hpp"

namespace drc {
namespace {

std::string temp_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("drc_image_files_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

Frame render_c60_like() {
  // A ball on a small grid: enough to have hits, misses, depth and normals.
  const Dims n{24, 24, 24};
  Volume v(n, DType::u8);
  auto* data = static_cast<std::uint8_t*>(v.raw_bytes());
  std::size_t i = 0;
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x, ++i)
        data[i] = (x - 11.5) * (x - 11.5) + (y - 12) * (y - 12) + (z - 11) * (z - 11) < 64 ? 9 : 0;
  const View view(n, {3, 5, 7});
  const Screen screen = make_screen(view, 40);
  return render_frame(find_kernel("fr_ray"), {v, view, screen, RenderParams{}}, {});
}

TEST(ImageFiles, FormatsByExtension) {
  EXPECT_EQ(image_format_for("a/b.PNG", "--out"), ImageFormat::png);
  EXPECT_EQ(image_format_for("x.pfm", "--out"), ImageFormat::pfm);
  EXPECT_EQ(image_format_for("x.nrrd", "--depth"), ImageFormat::nrrd);
  try {
    image_format_for("x.bmp", "--out");
    FAIL() << "x.bmp accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--out 'x.bmp'"), std::string::npos) << m;
    EXPECT_NE(m.find("png, pfm"), std::string::npos) << m;
  }
  EXPECT_THROW(image_format_for("noext", "--out"), std::invalid_argument);
  EXPECT_THROW(image_format_for("x.jpg", "--depth"), std::invalid_argument);
}

TEST(ImageFiles, ExrHoldsColourDepthNormalAndHitMask) {
  if (!have_openexr()) GTEST_SKIP() << "built without OpenEXR";
  const Frame f = render_c60_like();
  const ScreenImage& s = f.screen;
  const std::string path = temp_file("c.exr");
  write_image_file(path, encode_screen_image(ImageFormat::exr, projection_image(s), s, false));
  const ExrImage e = read_exr(path);
  std::filesystem::remove(path);
  ASSERT_EQ(e.width, s.width);
  ASSERT_EQ(e.height, s.height);
  for (const char* name : {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z", "value"}) {
    ASSERT_NE(e.channel(name), nullptr) << name;
  }
  int hits = 0;
  for (std::size_t i = 0; i < s.hit.size(); ++i) {
    const bool hit = s.hit[i] != 0;
    hits += hit;
    EXPECT_EQ((*e.channel("A"))[i], hit ? 1.0f : 0.0f) << i;
    EXPECT_EQ((*e.channel("Z"))[i], hit ? s.depth[i] : -1.0f) << i;  // float: exact
    if (hit) {
      EXPECT_EQ((*e.channel("N.X"))[i], s.normal[3 * i]) << i;
      EXPECT_NEAR((*e.channel("R"))[i], s.shade[i], 1e-3) << i;  // half
    }
  }
  EXPECT_GT(hits, 100);

  const std::string dpath = temp_file("d.exr");
  write_image_file(dpath,
                   encode_scalar_image(ImageFormat::exr, {s.width, s.height, s.depth, -1.0f}));
  const ExrImage d = read_exr(dpath);
  std::filesystem::remove(dpath);
  ASSERT_NE(d.channel("Y"), nullptr);
  EXPECT_EQ(*d.channel("Y"), s.depth);
}

TEST(ImageFiles, DepthPng16MapsHitsAndMarksMisses) {
  const Frame f = render_c60_like();
  const ScreenImage& s = f.screen;
  const std::string path = temp_file("d.png");
  write_image_file(path,
                   encode_scalar_image(ImageFormat::png, {s.width, s.height, s.depth, -1.0f}));
  int w = 0, h = 0;
  const std::vector<std::uint16_t> codes = read_png16(path, w, h);
  std::filesystem::remove(path);
  ASSERT_EQ(w, s.width);
  ASSERT_EQ(h, s.height);
  float lo = 1e30f, hi = -1e30f;
  for (std::size_t i = 0; i < s.depth.size(); ++i) {
    if (s.hit[i]) {
      lo = std::min(lo, s.depth[i]);
      hi = std::max(hi, s.depth[i]);
    }
  }
  for (std::size_t i = 0; i < codes.size(); ++i) {
    if (!s.hit[i]) {
      EXPECT_EQ(codes[i], 0) << i;
      continue;
    }
    const double back = lo + (hi - lo) / 65534.0 * (codes[i] - 1);
    EXPECT_NEAR(back, s.depth[i], (hi - lo) / 65534.0) << i;
  }
}

TEST(ImageFiles, PfmAndNrrdAreFloatBuffers) {
  const std::vector<float> v{0.5f, -1.0f, 2.25f, 3.0f, 4.0f, 5.5f};
  const std::string pfm = encode_scalar_image(ImageFormat::pfm, {3, 2, v, -1.0f});
  const std::string path = temp_file("v.pfm");
  write_image_file(path, pfm);
  int w = 0, h = 0;
  EXPECT_EQ(read_pfm(path, w, h), v);
  std::filesystem::remove(path);
  const std::string nrrd = encode_scalar_image(ImageFormat::nrrd, {3, 2, v, -1.0f});
  ASSERT_EQ(nrrd.rfind("NRRD0004\n", 0), 0u);
  EXPECT_NE(nrrd.find("sizes: 3 2\n"), std::string::npos);
  float back[6];
  std::memcpy(back, nrrd.data() + nrrd.size() - sizeof back, sizeof back);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(back[i], v[i]);
}

TEST(CameraFile, RoundTripsExactly) {
  Camera c;
  c.direction = {1024, -341, 77};
  c.up = {0, 1, 0.25};
  c.frame.width = 320;
  c.frame.height = 200;
  c.frame.zoom = 1.0 / 3.0;
  c.frame.pan[0] = 0.1;
  c.frame.pan[1] = -2.7;
  c.frame.extent = 123.456789012345678;
  c.frame.center_offset = {1e-17, 3.3, -0.7};
  c.spacing = {1, 1, 3};
  c.background = {0.1, 0.2, 0.3};
  const Camera back = camera_from_json(nlohmann::json::parse(camera_json(c).dump(2)));
  EXPECT_TRUE(back == c);
  // A render record holds it under "camera".
  const nlohmann::json record = {{"kernel", "fr_ray"}, {"camera", camera_json(c)}};
  EXPECT_TRUE(camera_from_json(record) == c);
}

TEST(CameraFile, RefusesBadInputWithItsPath) {
  nlohmann::json j = camera_json(Camera{{1, 0, 0}, {}, {}, {1, 1, 1}, {0, 0, 0}});
  j["width"] = 1;
  j["height"] = 1;
  EXPECT_NO_THROW(camera_from_json(j));
  auto refused = [](nlohmann::json bad, const std::string& where) {
    try {
      camera_from_json(bad);
      ADD_FAILURE() << "accepted: " << bad.dump();
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    }
  };
  nlohmann::json b = j;
  b["zoom"] = 0;
  refused(b, "/zoom");
  b = j;
  b["direction"] = {0, 0, 0};
  refused(b, "zero");
  b = j;
  b["extra"] = 1;
  refused(b, "/extra");
  b = j;
  b["projection"] = "perspective";
  refused(b, "/projection");
  b = j;
  b["width"] = 0;
  refused(b, "/width");
  b = j;
  b["background"] = {0, 2, 0};
  refused(b, "/background");
  b = j;
  b.erase("up");
  refused(b, "up");
}

TEST(Screen, SizesZoomPanAndFit) {
  const View view({40, 30, 20}, {3, 5, 7});
  ScreenFrame f;
  f.width = 320;
  f.height = 200;
  const Screen s = make_screen(view, f, {});
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 200);
  EXPECT_DOUBLE_EQ(s.pitch, 2 * view.bounding_radius() / 320);
  f.zoom = 2;
  EXPECT_DOUBLE_EQ(make_screen(view, f, {}).pitch, s.pitch / 2);
  // Fit: a box smaller than the volume gives a finer pitch, centred on the box.
  const ScreenFrame fit = fit_frame(view, f, {}, {10, 10, 5}, {20, 15, 10});
  EXPECT_LT(fit.extent, 2 * view.bounding_radius());
  EXPECT_GT(fit.extent, 10);
  int w = 0, h = 0;
  parse_screen_size("320x200", w, h);
  EXPECT_EQ(w, 320);
  EXPECT_EQ(h, 200);
  parse_screen_size("64", w, h);
  EXPECT_EQ(h, 64);
  EXPECT_THROW(parse_screen_size("0x4", w, h), std::invalid_argument);
  EXPECT_THROW(parse_screen_size("4x", w, h), std::invalid_argument);
  EXPECT_THROW(parse_screen_size("-3", w, h), std::invalid_argument);
}

}  // namespace
}  // namespace drc
