// Generators: Marschner-Lobb against its formula and hand-computed values, Shepp-Logan at known
// points of the phantom, the cloud's fill fraction, checkerboard and ramp, and their parameters.
#include "harness/scenes/generators.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "harness/io/volume_source.hpp"

namespace drc {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(MarschnerLobb, KnownValues) {
  // Origin: (1 - sin 0 + 0.25 (1 + cos(12 pi))) / 2.5 = 1.5 / 2.5.
  EXPECT_NEAR(marschner_lobb(0, 0, 0), 0.6, 1e-12);
  // z = 1: (1 - 1 + 0.25 * 2) / 2.5.
  EXPECT_NEAR(marschner_lobb(0, 0, 1), 0.2, 1e-12);
  // r = 1: cos(2 pi 6 cos(pi / 2)) = 1 again; z = -1: (2 + 0.5) / 2.5.
  EXPECT_NEAR(marschner_lobb(1, 0, -1), 1.0, 1e-12);
  // r = 2/3: cos(pi r / 2) = 1/2, cos(6 pi) = 1; with f_M = 3 it is cos(3 pi) = -1.
  EXPECT_NEAR(marschner_lobb(2.0 / 3, 0, 0, 3.0), 1.0 / 2.5, 1e-12);
}

TEST(MarschnerLobb, VolumeSamplesTheFormulaOnTheGrid) {
  const Dims d{9, 7, 5};
  const Volume v = generate("marschner_lobb", d, 1, {{"fm", "4"}, {"alpha", "0.5"}}, 1 << 20);
  ASSERT_EQ(v.dtype(), DType::f32);
  for (std::int64_t z = 0; z < d[2]; ++z)
    for (std::int64_t y = 0; y < d[1]; ++y)
      for (std::int64_t x = 0; x < d[0]; ++x) {
        const double ex =
            marschner_lobb(-1 + 2.0 * x / 8, -1 + 2.0 * y / 6, -1 + 2.0 * z / 4, 4, 0.5);
        ASSERT_NEAR(v.value(v.index(x, y, z)), ex, 1e-6) << x << "," << y << "," << z;
      }
  const auto [lo, hi] = generate("marschner_lobb", {33, 33, 33}, 1, {}, 1 << 20).range();
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_NEAR(generate("marschner_lobb", {3, 3, 3}, 1, {}, 1 << 20).value(13), 0.6,
              1e-7);  // centre
}

TEST(SheppLogan, KnownValuesOfThePhantom) {
  EXPECT_NEAR(shepp_logan(0, 0, 0), 0.2, 1e-12);         // brain: 1 - 0.8
  EXPECT_NEAR(shepp_logan(0, 0.9, 0), 1.0, 1e-12);       // skull: outer ellipsoid only
  EXPECT_NEAR(shepp_logan(0.95, 0.95, 0.95), 0, 1e-12);  // outside the head
  EXPECT_NEAR(shepp_logan(0, 0, 0.9), 0, 1e-12);         // above it (c = 0.81)
  EXPECT_NEAR(shepp_logan(0.22, 0, 0), 0.0, 1e-12);      // right ventricle: 1 - 0.8 - 0.2
  EXPECT_NEAR(shepp_logan(-0.22, 0, 0), 0.0, 1e-12);     // left ventricle
  EXPECT_NEAR(shepp_logan(0, 0.1, 0.25), 0.3, 1e-12);    // a small tumour: 0.2 + 0.1
  EXPECT_NEAR(shepp_logan(0, 0.35, -0.15), 0.3, 1e-12);
  EXPECT_NEAR(shepp_logan(0, 0, 0, false), 1.02, 1e-12);  // original contrasts: 2 - 0.98
  const Volume v = generate("shepp_logan", {65, 65, 65}, 1, {}, 1 << 22);
  EXPECT_NEAR(v.value(v.index(32, 32, 32)), 0.2, 1e-7);
  const Volume o = generate("shepp_logan", {65, 65, 65}, 1, {{"variant", "original"}}, 1 << 22);
  EXPECT_NEAR(o.value(o.index(32, 32, 32)), 1.02, 1e-6);
}

TEST(Cloud, FillFractionWithinOnePercent) {
  const Dims d{48, 40, 32};
  const double n = 48.0 * 40 * 32;
  for (double fill : {0.02, 0.1, 0.3, 0.5, 0.9}) {
    for (std::uint64_t seed : {1u, 7u}) {
      const Volume v = generate("cloud", d, seed, {{"fill", std::to_string(fill)}}, 1 << 24);
      const double got = static_cast<double>(v.count_at_least(1)) / n;
      EXPECT_NEAR(got, fill, 0.01) << "fill " << fill << " seed " << seed;
    }
  }
  EXPECT_EQ(generate("cloud", d, 1, {{"fill", "0"}}, 1 << 24).count_at_least(1), 0u);
  EXPECT_EQ(generate("cloud", d, 1, {{"fill", "1"}}, 1 << 24).count_at_least(1), 48u * 40 * 32);
}

TEST(Cloud, DeterministicFromTheSeedAndSmooth) {
  const Dims d{24, 24, 24};
  const Volume a = generate("cloud", d, 3, {}, 1 << 24), b = generate("cloud", d, 3, {}, 1 << 24);
  const Volume c = generate("cloud", d, 4, {}, 1 << 24);
  std::size_t same = 0, differ = 0;
  for (std::size_t i = 0; i < a.voxel_count(); ++i) {
    same += a.value(i) == b.value(i);
    differ += a.value(i) != c.value(i);
  }
  EXPECT_EQ(same, a.voxel_count());
  EXPECT_GT(differ, a.voxel_count() / 10);
}

TEST(Checkerboard, CellsAlternate) {
  const Volume v =
      generate("checkerboard", {8, 8, 8}, 1, {{"cell", "2"}, {"lo", "10"}, {"hi", "20"}}, 1 << 20);
  EXPECT_EQ(v.value(v.index(0, 0, 0)), 10);
  EXPECT_EQ(v.value(v.index(1, 1, 1)), 10);
  EXPECT_EQ(v.value(v.index(2, 0, 0)), 20);
  EXPECT_EQ(v.value(v.index(2, 2, 0)), 10);
  EXPECT_EQ(v.value(v.index(2, 2, 2)), 20);
  EXPECT_EQ(v.count_at_least(15), 256u);
  const Volume f =
      generate("checkerboard", {4, 4, 4}, 1, {{"dtype", "float32"}, {"hi", "0.5"}}, 1 << 20);
  EXPECT_EQ(f.dtype(), DType::f32);
}

TEST(Ramp, LinearAlongTheAxis) {
  const Volume x = generate("ramp", {6, 2, 2}, 1, {}, 1 << 20);
  for (std::int64_t i = 0; i < 6; ++i)
    EXPECT_EQ(x.value(x.index(i, 1, 1)), std::round(255.0 * i / 5));
  const Volume z =
      generate("ramp", {2, 2, 5}, 1,
               {{"axis", "z"}, {"lo", "100"}, {"hi", "500"}, {"dtype", "uint16"}}, 1 << 20);
  EXPECT_EQ(z.value(z.index(1, 0, 0)), 100);
  EXPECT_EQ(z.value(z.index(0, 1, 4)), 500);
  EXPECT_EQ(z.value(z.index(0, 0, 2)), 300);
  const Volume d = generate("ramp", {3, 3, 3}, 1,
                            {{"axis", "diagonal"}, {"dtype", "float32"}, {"hi", "3"}}, 1 << 20);
  EXPECT_NEAR(d.value(d.index(2, 1, 0)), 1.5, 1e-6);  // 3 * (1 + 1/2 + 0) / 3
}

TEST(Generators, ParametersAreChecked) {
  EXPECT_NE(error_of([] {
              generate("cloud", {8, 8, 8}, 1, {{"fil", "0.2"}}, 1 << 20);
            }).find("unknown parameter 'fil'"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              generate("cloud", {8, 8, 8}, 1, {{"fill", "1.5"}}, 1 << 20);
            }).find("fill=1.5"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              generate("ramp", {8, 8, 8}, 1, {{"axis", "w"}}, 1 << 20);
            }).find("one of x, y, z"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              generate("shepp_logan", {1000, 1000, 1000}, 1, {}, 1 << 20);
            }).find("memory limit"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              generate("cloud", {1000, 1000, 1000}, 1, {}, 1 << 20);
            }).find("memory limit"),
            std::string::npos);
}

TEST(Generators, ThroughLoadVolume) {
  VolumeSource s;
  s.scene = "cloud";
  s.dims = {16, 16, 16};
  s.params = {{"fill", "0.25"}};
  const LoadedVolume l = load_volume(s);
  EXPECT_EQ(l.format, "generator");
  EXPECT_FALSE(l.scene.has_value());
  EXPECT_EQ(l.volume.count_at_least(1), 1024u);
  s.scene = "c60";
  EXPECT_NE(error_of([&] { load_volume(s); }).find("scene c60: unknown parameter 'fill'"),
            std::string::npos);
  s.params.clear();
  s.scene = "nope";
  const std::string e = error_of([&] { load_volume(s); });
  EXPECT_NE(e.find("c60"), std::string::npos);
  EXPECT_NE(e.find("marschner_lobb"), std::string::npos);
  s.scene = "c60";
  s.dims = {std::int64_t{1} << 40, std::int64_t{1} << 40,
            std::int64_t{1} << 40};  // product overflows
  EXPECT_NE(error_of([&] { load_volume(s); }).find("memory limit"), std::string::npos);
}

}  // namespace
}  // namespace drc
