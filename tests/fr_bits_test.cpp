// fr_bits (kernels/fr_bits.cpp, the bit-sliced first hit) against fr_ray, bit for bit: the ray
// image (depth, hit_x, value) and the counters (rays.rectangle, rays.crossing, rays.hit equal;
// visits.tested + visits.proven_empty = fr_ray's visits.tested), in first-hit and visit-all modes,
// for the vector path and the portable 64-bit path, on every one of the 48 sign/axis classes plus
// axis and exact-diagonal directions, dims from 1x1x1 to thin and odd shapes (runs past 64 and 512
// bits, one 1024-long axis), uint8, uint16 and float32 with NaN voxels, thresholds that hit
// everything, nothing (NaN, above the type), or something; at several tilings and 1 and 2
// threads. The verify instantiation goes through the shared verifier (exactly once in visit-all,
// front set in first hit, tested + skipped = n0 n1 n2) and its counters must equal the timed
// path's. Also: a prepared object serves every view of its class and threshold and is refused
// for another class or threshold; other projections are refused by the registry.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "harness/core/bit_slices.hpp"
#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/verify.hpp"
#include "kernels/kernels.hpp"

namespace drc {
namespace {

struct Result {
  RayImage rays;
  Counters counters;
};

Result cast_with(const KernelInfo& kernel, const Volume& volume, const View& view,
                 const RenderParams& params, const ParallelOptions& parallel, const void* prepared,
                 VisitCounts* visits = nullptr) {
  const Screen screen = make_screen(view, 4);
  const KernelInput in{volume, view, screen, params, prepared};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, in, parallel, buffers, frame.counters);
  return {frame.rays, frame.counters};
}

std::string counters_text(const Counters& c) {
  return fmt::format("rectangle {} crossing {} hit {} visits {} skipped {}", c.rays_rectangle,
                     c.rays_crossing, c.rays_hit, c.voxels_tested, c.voxels_proven_empty);
}

std::string first_difference(const RayImage& a, const RayImage& b) {
  if (a.rows != b.rows || a.cols != b.cols || a.k1_min != b.k1_min || a.k2_min != b.k2_min) {
    return "ray image shapes differ";
  }
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    if (a.depth[i] != b.depth[i] || a.hit_x[i] != b.hit_x[i] ||
        std::memcmp(&a.value[i], &b.value[i], sizeof(float)) != 0) {
      return fmt::format("ray ({},{}): fr_bits depth {} hit_x {} value {}, fr_ray {} {} {}",
                         a.k1_min + static_cast<std::int64_t>(i) / a.cols,
                         a.k2_min + static_cast<std::int64_t>(i) % a.cols, a.depth[i], a.hit_x[i],
                         a.value[i], b.depth[i], b.hit_x[i], b.value[i]);
    }
  }
  return "";
}

// Same rays, same hits: the ray counters equal, and tested + skipped = fr_ray's tests.
bool same_counters(const Counters& got, const Counters& ref) {
  return got.rays_rectangle == ref.rays_rectangle && got.rays_crossing == ref.rays_crossing &&
         got.rays_hit == ref.rays_hit &&
         got.voxels_tested + got.voxels_proven_empty == ref.voxels_tested &&
         ref.voxels_proven_empty == 0;
}

// A random volume of dtype t: about `fill` of the voxels above the threshold's side, the rest
// below; float volumes also get NaN voxels (never object).
Volume random_volume(const Dims& dims, DType t, double fill, std::uint64_t seed) {
  Volume v(dims, t);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (std::size_t i = 0; i < v.voxel_count(); ++i) {
    const double r = uni(rng);
    const bool object = r < fill;
    switch (t) {
      case DType::u8:
        v.set(i,
              object ? 128 + static_cast<double>(rng() % 128) : static_cast<double>(rng() % 128));
        break;
      case DType::u16:
        v.set(i, object ? 40000 + static_cast<double>(rng() % 25000)
                        : static_cast<double>(rng() % 40000));
        break;
      case DType::f32:
        if (uni(rng) < 0.1) {
          v.data<float>()[i] = std::numeric_limits<float>::quiet_NaN();
        } else {
          v.data<float>()[i] = static_cast<float>(object ? 0.5 + 0.5 * uni(rng) : 0.5 * uni(rng));
        }
        break;
    }
  }
  return v;
}

// The threshold of the random volumes' "object" side in each type.
double object_threshold(DType t) {
  switch (t) {
    case DType::u8:
      return 128;
    case DType::u16:
      return 39999.5;  // binarizes as 40000
    case DType::f32:
      break;
  }
  return 0.5;
}

const KernelInfo& fr_ray() {
  return find_kernel("fr_ray");
}

// fr_bits (vector and portable paths) against fr_ray in both modes, timed and verify paths.
// Returns the number of failures (each reported with what replays it).
int compare_case(const Volume& volume, const IVec3& d, double threshold,
                 const ParallelOptions& parallel, bool verify) {
  const View view(volume.dims(), d);
  const Dims& n = volume.dims();
  int failures = 0;
  // cast() hands fr_bits whole rows (KernelInfo::whole_rows); the copies without it get tiles
  // cut anywhere in a row as well, as any caller of the kernel may hand it.
  KernelInfo columns = find_kernel("fr_bits"), portable_columns = fr_bits_portable_kernel();
  columns.whole_rows = portable_columns.whole_rows = false;
  const KernelInfo kernels[] = {find_kernel("fr_bits"), fr_bits_portable_kernel(), columns,
                                portable_columns};
  for (bool early : {true, false}) {
    RenderParams params;
    params.threshold = threshold;
    params.early_termination = early;
    const std::string where =
        fmt::format("dir ({},{},{}) dims {}x{}x{} {} threshold {} {} grain {} threads {}", d[0],
                    d[1], d[2], n[0], n[1], n[2], dtype_name(volume.dtype()), threshold,
                    early ? "first-hit" : "visit-all", parallel.grain, active_threads());
    const Result ref = cast_with(fr_ray(), volume, view, params, parallel, nullptr);
    for (const KernelInfo& kernel : kernels) {
      const std::shared_ptr<const void> prepared = prepare_kernel(kernel, volume, view, params);
      const Result got = cast_with(kernel, volume, view, params, parallel, prepared.get());
      if (!(got.rays == ref.rays) || !same_counters(got.counters, ref.counters)) {
        ++failures;
        ADD_FAILURE() << kernel.name << " != fr_ray: " << where << "\n  "
                      << first_difference(got.rays, ref.rays) << "\n  " << kernel.name << " "
                      << counters_text(got.counters) << "\n  fr_ray "
                      << counters_text(ref.counters);
        continue;
      }
      if (!verify) continue;
      VisitCounts visits(volume.voxel_count());
      const Result checked =
          cast_with(kernel, volume, view, params, parallel, prepared.get(), &visits);
      const VisitReport report = verify_fr(volume, view, params, checked.rays, visits, kernel.name);
      std::uint64_t tested = 0;
      for (std::size_t i = 0; i < visits.size(); ++i) tested += visits[i];
      const Counters& c = checked.counters;
      const bool ok = report.ok() && checked.rays == ref.rays && c == got.counters &&
                      c.voxels_tested == tested && c.voxels_proven_empty == report.skipped &&
                      report.skipped_twice == 0 &&
                      (early || c.voxels_tested + c.voxels_proven_empty == volume.voxel_count());
      if (!ok) {
        ++failures;
        ADD_FAILURE() << kernel.name << " verify path: " << where << "\n  " << report.first_bad
                      << "\n  verify " << counters_text(c) << " (per voxel: tested " << tested
                      << ", skipped " << report.skipped << ", twice " << report.skipped_twice
                      << ")\n  timed " << counters_text(got.counters);
      }
    }
  }
  return failures;
}

// The 48 sign/axis classes: a permutation of three distinct magnitudes (and of two equal ones,
// ties), every sign pattern.
std::vector<IVec3> class_directions() {
  const std::array<std::array<int, 3>, 6> perms = {
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  std::vector<IVec3> out;
  for (const IVec3& mag : {IVec3{7, 5, 2}, IVec3{13, 1, 12}}) {
    for (const auto& p : perms) {
      for (int signs = 0; signs < 8; ++signs) {
        IVec3 d{};
        for (int k = 0; k < 3; ++k) d[p[k]] = mag[k] * (((signs >> p[k]) & 1) ? -1 : 1);
        out.push_back(d);
      }
    }
  }
  return out;
}

// Axis directions of both signs, exact diagonals, two-way ties, zero components.
std::vector<IVec3> special_directions() {
  std::vector<IVec3> out;
  for (int a = 0; a < 3; ++a) {
    for (int s : {1, -1}) {
      IVec3 d{0, 0, 0};
      d[a] = s;
      out.push_back(d);
    }
  }
  for (int signs = 0; signs < 8; ++signs) {
    out.push_back({signs & 1 ? -1 : 1, signs & 2 ? -1 : 1, signs & 4 ? -1 : 1});
  }
  for (const IVec3& d : {IVec3{3, 3, 1}, IVec3{-2, 0, 2}, IVec3{0, 5, -5}, IVec3{4, 0, 1},
                         IVec3{0, -1, 3}, IVec3{1000003, 999999, -3}}) {
    out.push_back(d);
  }
  return out;
}

TEST(FrBits, EveryClassMatchesFrRay) {
  const ThreadLimit one(1);
  ParallelOptions parallel;
  parallel.grain = 1000;  // one tile: the whole rectangle
  std::set<std::pair<std::array<int, 3>, std::array<int, 3>>> classes;
  int failures = 0;
  std::uint64_t seed = 1;
  const std::vector<Dims> dims = {{9, 7, 5}, {5, 9, 7}, {7, 5, 9}, {70, 3, 4}, {3, 4, 70}};
  for (const IVec3& d : class_directions()) {
    const View v(dims[0], d);
    classes.insert({v.axes(), v.signs()});
    for (const Dims& n : dims) {
      for (DType t : {DType::u8, DType::u16, DType::f32}) {
        const Volume volume = random_volume(n, t, 0.08, seed++);
        failures += compare_case(volume, d, object_threshold(t), parallel, /*verify=*/true);
        if (failures > 5) FAIL() << "stopping after " << failures << " failures";
      }
    }
  }
  EXPECT_EQ(classes.size(), 24u) << "major axis x 8 sign patterns (Y, Z follow in index order)";
}

TEST(FrBits, AxisDiagonalAndTiesMatchFrRay) {
  const ThreadLimit one(1);
  ParallelOptions parallel;
  parallel.grain = 1000;
  int failures = 0;
  std::uint64_t seed = 100;
  for (const IVec3& d : special_directions()) {
    for (const Dims& n : {Dims{11, 13, 6}, Dims{1, 1, 1}, Dims{1, 13, 1}, Dims{65, 1, 2}}) {
      for (DType t : {DType::u8, DType::f32}) {
        const Volume volume = random_volume(n, t, 0.1, seed++);
        failures += compare_case(volume, d, object_threshold(t), parallel, true);
        if (failures > 5) FAIL() << "stopping after " << failures << " failures";
      }
    }
  }
}

// Runs longer than one piece (7 words = 448 bits) and than 512 bits, a 1024-long axis, 1x1x1.
TEST(FrBits, ThinAndLongVolumes) {
  const ThreadLimit one(1);
  ParallelOptions parallel;
  parallel.grain = 4096;
  int failures = 0;
  std::uint64_t seed = 200;
  const std::vector<Dims> dims = {{1, 1, 1},   {1, 1, 1024},  {1024, 1, 1}, {2, 3, 300},
                                  {3, 600, 2}, {1, 130, 129}, {64, 64, 1},  {2, 2, 513}};
  const std::vector<IVec3> all = {{1, 2, 3}, {-3, 1, 2}, {2, -3, -1}, {0, 0, 1},
                                  {1, 0, 0}, {0, -1, 0}, {5, 5, -5}};
  const std::vector<IVec3> few = {{1, 2, 3}, {-3, 1, 2}, {0, -1, 0}};
  for (const Dims& n : dims) {
    const bool small = n[0] * n[1] * n[2] <= 4096;
    for (const IVec3& d : small ? all : few) {
      for (double fill : {0.01, 0.5}) {
        const Volume volume = random_volume(n, DType::u8, fill, seed++);
        failures += compare_case(volume, d, 128, parallel, small);
        if (failures > 5) FAIL() << "stopping after " << failures << " failures";
      }
    }
  }
}

// Thresholds that hit everything (every ray stops at its entry), nothing (above the type, NaN),
// and in between, on every dtype; float volumes hold NaN voxels.
TEST(FrBits, ThresholdsEveryDtype) {
  const ThreadLimit one(1);
  ParallelOptions parallel;
  parallel.grain = 1000;
  int failures = 0;
  std::uint64_t seed = 300;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (DType t : {DType::u8, DType::u16, DType::f32}) {
    const Volume volume = random_volume({12, 10, 9}, t, 0.3, seed++);
    std::vector<double> thresholds = {-1e30, 0,   1,     0.25,  127.5, 128,
                                      255,   256, 65535, 65536, 1e30,  nan};
    if (t == DType::f32) {
      thresholds.push_back(std::nextafter(0.5, 0.0));
      thresholds.push_back(std::numeric_limits<double>::infinity());
      thresholds.push_back(-std::numeric_limits<double>::infinity());
    }
    for (double threshold : thresholds) {
      for (const IVec3& d : {IVec3{3, -5, 2}, IVec3{-1, -1, 4}}) {
        failures += compare_case(volume, d, threshold, parallel, true);
        if (failures > 5) FAIL() << "stopping after " << failures << " failures";
      }
    }
  }
}

// Tilings and thread counts: grains 1, 3, 16, 70 (tiles cut anywhere in a row of bits, so pieces
// straddle tile edges and shift both ways), every partitioner, 1 and 2 threads.
TEST(FrBits, TilingsAndThreads) {
  int failures = 0;
  std::uint64_t seed = 400;
  for (int threads : {1, 2}) {
    const ThreadLimit limit(threads);
    for (std::int64_t grain : {1, 3, 16, 70}) {
      for (Partitioner p : {Partitioner::automatic, Partitioner::simple, Partitioner::fixed}) {
        ParallelOptions parallel;
        parallel.grain = grain;
        parallel.partitioner = p;
        const Volume volume = random_volume({23, 140, 17}, DType::u8, 0.02, seed++);
        for (const IVec3& d : {IVec3{2, 9, -4}, IVec3{-7, 1, 1}}) {
          failures += compare_case(volume, d, 128, parallel, grain >= 16);
          if (failures > 5) FAIL() << "stopping after " << failures << " failures";
        }
      }
    }
  }
}

// cast() splits a whole-rows kernel's rectangle by rows only (each tile spans every column and
// has more than grain / 2 rows: the halves of a range larger than the grain), and another
// kernel's both ways.
std::mutex tiles_mutex;
std::vector<Tile> tiles_seen;
void record_tile(const KernelInput&, const Tile& tile, FrameBuffers&, Counters&) {
  const std::lock_guard<std::mutex> lock(tiles_mutex);
  tiles_seen.push_back(tile);
}

TEST(Cast, WholeRowsKernelsGetFullWidthTiles) {
  const Volume volume = random_volume({40, 30, 35}, DType::u8, 0.02, 5);
  const View view(volume.dims(), {9, 4, -2});
  const Screen screen = make_screen(view, 4);
  const KernelInput in{volume, view, screen, RenderParams{}, nullptr};
  for (bool whole_rows : {true, false}) {
    KernelInfo k = find_kernel("fr_bits");
    k.run = &record_tile;
    k.whole_rows = whole_rows;
    for (int threads : {1, 2}) {
      const ThreadLimit limit(threads);
      ParallelOptions parallel;
      parallel.grain = 4;
      tiles_seen.clear();
      Frame frame;
      prepare_frame(k, view, screen, frame);
      FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
      cast(k, in, parallel, buffers, frame.counters);
      std::int64_t rays = 0;
      bool full_width = true;
      for (const Tile& t : tiles_seen) {
        rays += (t.r1 - t.r0) * (t.c1 - t.c0);
        full_width = full_width && t.c0 == view.k2_min() && t.c1 == view.k2_max() + 1;
        if (whole_rows) {
          EXPECT_GE(t.r1 - t.r0, 2);  // halves of a range larger than 4
        }
      }
      EXPECT_EQ(rays, view.ray_count()) << "tiles cover the rectangle once";
      EXPECT_GT(tiles_seen.size(), 1u);
      EXPECT_EQ(full_width, whole_rows) << threads << " threads";
    }
  }
}

// A prepared object serves every view of its class (dims, major axis, signs) and binarized
// threshold; it is refused for another class or threshold with a message.
TEST(FrBits, PreparedPerViewClass) {
  const ThreadLimit one(1);
  const KernelInfo& kernel = find_kernel("fr_bits");
  const Volume volume = random_volume({20, 17, 15}, DType::u8, 0.05, 7);
  RenderParams params;
  params.threshold = 127.5;  // binarizes as 128
  const View first(volume.dims(), {9, 4, -2});
  const std::shared_ptr<const void> prepared = prepare_kernel(kernel, volume, first, params);
  ParallelOptions parallel;
  // Other directions of the same class, and an equivalent threshold: no new preparation.
  RenderParams same = params;
  same.threshold = 128;
  for (const IVec3& d : {IVec3{9, 4, -2}, IVec3{5, 5, -1}, IVec3{1000, 3, -999}, IVec3{2, 0, -1}}) {
    const View view(volume.dims(), d);
    const Result ref = cast_with(fr_ray(), volume, view, same, parallel, nullptr);
    const Result got = cast_with(kernel, volume, view, same, parallel, prepared.get());
    EXPECT_TRUE(got.rays == ref.rays && same_counters(got.counters, ref.counters))
        << "dir " << d[0] << "," << d[1] << "," << d[2] << ": "
        << first_difference(got.rays, ref.rays);
  }
  const View other_class(volume.dims(), {9, -4, -2});
  EXPECT_THROW(cast_with(kernel, volume, other_class, params, parallel, prepared.get()),
               std::invalid_argument);
  RenderParams other_threshold = params;
  other_threshold.threshold = 129;
  EXPECT_THROW(cast_with(kernel, volume, first, other_threshold, parallel, prepared.get()),
               std::invalid_argument);
  const auto* bits = static_cast<const BitSlices*>(prepared.get());
  EXPECT_TRUE(bits->serves(first, DType::u8, 128));
  EXPECT_FALSE(bits->serves(first, DType::u16, 128));
}

// PreparedCache (what drc run keeps across cases): reuse within fr_bits' class and binarized
// threshold and within fr_slice's class at any threshold; a new preparation for another class,
// threshold (fr_bits), kernel or volume; frames from a reused preparation are fr_ray's bit for bit.
TEST(PreparedCache, ReusesWhatServesAndNothingElse) {
  const ThreadLimit one(1);
  const KernelInfo& bits = find_kernel("fr_bits");
  const KernelInfo& slice = find_kernel("fr_slice");
  const Volume volume = random_volume({20, 17, 15}, DType::u8, 0.05, 7);
  const Volume other = random_volume({20, 17, 15}, DType::u8, 0.05, 8);
  RenderParams params;
  params.threshold = 128;
  ParallelOptions parallel;
  PreparedCache cache;
  const View first(volume.dims(), {9, 4, -2});
  const std::shared_ptr<const void> made = cache.get(bits, volume, first, params);
  EXPECT_FALSE(cache.reused());
  for (const IVec3& d : {IVec3{5, 5, -1}, IVec3{1000, 3, -999}}) {
    const View view(volume.dims(), d);
    const std::shared_ptr<const void> p = cache.get(bits, volume, view, params);
    EXPECT_TRUE(cache.reused());
    EXPECT_EQ(p.get(), made.get());
    const Result ref = cast_with(fr_ray(), volume, view, params, parallel, nullptr);
    const Result got = cast_with(bits, volume, view, params, parallel, p.get());
    EXPECT_TRUE(got.rays == ref.rays && same_counters(got.counters, ref.counters))
        << first_difference(got.rays, ref.rays);
  }
  cache.get(bits, volume, View(volume.dims(), {9, -4, -2}), params);  // another class
  EXPECT_FALSE(cache.reused());
  RenderParams higher = params;
  higher.threshold = 129;
  cache.get(bits, volume, View(volume.dims(), {9, -4, -2}), higher);  // another threshold
  EXPECT_FALSE(cache.reused());
  cache.get(bits, other, View(volume.dims(), {9, -4, -2}), higher);  // another volume
  EXPECT_FALSE(cache.reused());
  // fr_slice's layout serves every threshold of its class.
  cache.get(slice, volume, first, params);
  EXPECT_FALSE(cache.reused());  // another kernel
  const std::shared_ptr<const void> layout = cache.get(slice, volume, first, higher);
  EXPECT_TRUE(cache.reused());
  const Result ref = cast_with(fr_ray(), volume, first, higher, parallel, nullptr);
  const Result got = cast_with(slice, volume, first, higher, parallel, layout.get());
  EXPECT_TRUE(got.rays == ref.rays) << first_difference(got.rays, ref.rays);
  cache.clear();
  cache.get(slice, volume, first, params);
  EXPECT_FALSE(cache.reused());
}

// A threshold change within the class: fr_bits builds its new bits from the kept ones (the slice
// copy is shared, not rebuilt) and casts fr_ray's image bit for bit; another class, another
// volume or a cleared cache prepare from scratch.
TEST(PreparedCache, ThresholdChangeKeepsTheSliceCopy) {
  const ThreadLimit one(1);
  const KernelInfo& bits = find_kernel("fr_bits");
  const Volume volume = random_volume({20, 17, 15}, DType::u8, 0.3, 11);
  const Volume other = random_volume({20, 17, 15}, DType::u8, 0.3, 12);
  ParallelOptions parallel;
  PreparedCache cache;
  const View view(volume.dims(), {9, 4, -2});
  RenderParams params;
  params.threshold = 200;
  const auto first = cache.get(bits, volume, view, params);
  EXPECT_FALSE(cache.reused());
  EXPECT_FALSE(cache.derived());
  const SliceLayout* copy = &static_cast<const BitSlices*>(first.get())->layout();
  for (double t : {40.0, 128.0, 255.0, 256.0, 0.0}) {
    RenderParams changed = params;
    changed.threshold = t;
    const auto p = cache.get(bits, volume, View(volume.dims(), {5, 5, -1}), changed);
    EXPECT_FALSE(cache.reused()) << t;
    EXPECT_TRUE(cache.derived()) << t;
    const auto* b = static_cast<const BitSlices*>(p.get());
    EXPECT_EQ(&b->layout(), copy) << t;
    EXPECT_TRUE(b->serves(view, DType::u8, t)) << t;
    for (const IVec3& d : {IVec3{9, 4, -2}, IVec3{5, 5, -1}}) {
      const View v(volume.dims(), d);
      const Result ref = cast_with(fr_ray(), volume, v, changed, parallel, nullptr);
      const Result got = cast_with(bits, volume, v, changed, parallel, p.get());
      EXPECT_TRUE(got.rays == ref.rays && same_counters(got.counters, ref.counters))
          << "threshold " << t << ": " << first_difference(got.rays, ref.rays);
    }
  }
  cache.get(bits, volume, View(volume.dims(), {9, -4, -2}), params);  // another class
  EXPECT_FALSE(cache.derived());
  cache.get(bits, other, View(volume.dims(), {9, -4, -2}), params);  // another volume
  EXPECT_FALSE(cache.derived());
  cache.clear();
  cache.get(bits, other, View(volume.dims(), {9, -4, -2}), params);
  EXPECT_FALSE(cache.reused() || cache.derived());
}

// The capability check of the registry: fr_bits serves first_hit only.
TEST(FrBits, OtherProjectionsRefused) {
  const KernelInfo& kernel = find_kernel("fr_bits");
  EXPECT_EQ(kernel.projections, projection_bit(Projection::first_hit));
  RenderParams params;
  for (Projection p : {Projection::mip, Projection::xray, Projection::composite}) {
    params.projection = p;
    if (p == Projection::composite) params.transfer = default_transfer_function(255);
    EXPECT_THROW(check_kernel_projection(kernel, params), std::invalid_argument)
        << projection_name(p);
  }
}

}  // namespace
}  // namespace drc
