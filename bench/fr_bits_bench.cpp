// fr_bits (kernels/fr_bits.cpp), measured: the bit-sliced cast and its preparation, with fr_slice
// (its fastest exact peer) in the same run so that ratios come side by side. Registered at static
// initialization next to bench/drc_bench.cpp's benchmarks; filter with
//   build/bench/drc_bench --benchmark_filter='^bits/'
//
//   bits/cast/<kernel>/<scene>/<view>/t<threads>/g<grain>   cast() over oneTBB capped at
//       <threads>, first hit, prepared: the MRI head "brainsmall" (128x128x84, threshold 40;
//       configs/volumes/brainsmall.nhdr) and spheres at 128^3, 256^3, 512^3 (threshold 1). Grain
//       4096 is one tile per frame (whole rows of the ray image); the 2-thread runs use grain 128
//       so that the frame splits. Counters: Gvox/s = volume voxels per second (what "G voxels
//       decided per second" of shared/design/bit-slice.md counts), Gdecided/s = voxels tested +
//       proven empty in front of and including each hit per second, and the counts.
//   bits/prepare/<scene>/{class,threshold}   1 thread: a change of view class (the slice copy +
//       binarization: everything) and a change of threshold (binarization of a kept copy).
// Run 1-thread figures under `taskset -c 0` and `taskset -c 1` (the two vCPUs of the shared
// machine are unequal) and record `uptime` with them.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "harness/core/bit_slices.hpp"
#include "harness/core/screen.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "kernels/kernels.hpp"

namespace drc {
namespace {

struct Case {
  std::string scene;  // "head" or "spheres"
  std::int64_t n;     // spheres: n^3
  std::string view;
  IVec3 d;
  double threshold;
};

const Volume& bench_volume(const std::string& scene, std::int64_t n) {
  static std::map<std::string, std::unique_ptr<Volume>> cache;
  auto& slot = cache[fmt::format("{}/{}", scene, n)];
  if (!slot) {
    if (scene == "head") {
      VolumeSource src;
      src.file = DRC_SOURCE_DIR "/configs/volumes/brainsmall.nhdr";
      slot = std::make_unique<Volume>(load_volume(src).volume);
    } else {
      const Dims dims{n, n, n};
      slot = std::make_unique<Volume>(voxelize(make_scene(scene, dims, 1), dims));
    }
  }
  return *slot;
}

std::string case_name(const Case& c) {
  return c.scene == "head" ? std::string("head") : fmt::format("{}{}", c.scene, c.n);
}

// The last preparation asked for, kept while the same key is asked for (one 512^3 copy at a time).
const void* prepared_for(const KernelInfo& kernel, const Volume& volume, const View& view,
                         const RenderParams& params, const std::string& key) {
  static std::string cached_key;
  static std::shared_ptr<const void> cached;
  if (kernel.prepare == nullptr) return nullptr;
  if (key != cached_key) {
    cached.reset();
    cached = prepare_kernel(kernel, volume, view, params);
    cached_key = key;
  }
  return cached.get();
}

void cast_benchmark(benchmark::State& state, const std::string& kernel_name, const Case& c,
                    int threads, std::int64_t grain) {
  const KernelInfo& kernel = find_kernel(kernel_name);
  const Volume& volume = bench_volume(c.scene, c.n);
  const View view(volume.dims(), c.d);
  const Screen screen = make_screen(view, 4);
  const ThreadLimit limit(threads);
  RenderParams params;
  params.threshold = c.threshold;
  const std::string key = fmt::format("{}/{}/{}", kernel_name, case_name(c), c.view);
  const KernelInput in{volume, view, screen, params,
                       prepared_for(kernel, volume, view, params, key)};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
  ParallelOptions parallel;
  parallel.grain = grain;
  Counters counters;
  for (auto _ : state) {
    // The same view every frame writes the same hits: the ray image needs no reset between
    // frames (front_voxels reads this frame's hits).
    counters = {};
    cast(kernel, in, parallel, buffers, counters);
    benchmark::DoNotOptimize(frame.rays.depth.data());
    benchmark::ClobberMemory();
  }
  const auto decided = static_cast<double>(counters.voxels_decided());
  state.counters["Gvox/s"] = benchmark::Counter(static_cast<double>(volume.voxel_count()) * 1e-9,
                                                benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Gdecided/s"] =
      benchmark::Counter(decided * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["tested"] = static_cast<double>(counters.voxels_tested);
  state.counters["proven_empty"] = static_cast<double>(counters.voxels_proven_empty);
  state.counters["hits"] = static_cast<double>(counters.rays_hit);
  state.counters["threads"] = active_threads();
}

// `what`: "class" prepares everything (a new view class), "threshold" only binarizes a kept copy.
void prepare_benchmark(benchmark::State& state, const Case& c, const std::string& what) {
  const Volume& volume = bench_volume(c.scene, c.n);
  const View view(volume.dims(), c.d);
  const ThreadLimit limit(1);
  RenderParams params;
  params.threshold = c.threshold;
  const KernelInfo& kernel = find_kernel("fr_bits");
  std::shared_ptr<const void> kept = prepare_kernel(kernel, volume, view, params);
  const auto layout = static_cast<const BitSlices*>(kept.get())->shared_layout();
  std::uint64_t words = 0, pieces = 0;
  for (auto _ : state) {
    if (what == "class") {
      std::shared_ptr<const void> p = prepare_kernel(kernel, volume, view, params);
      words = static_cast<const BitSlices*>(p.get())->kept_words();
      pieces = static_cast<const BitSlices*>(p.get())->pieces();
      benchmark::DoNotOptimize(p.get());
    } else {
      const BitSlices bits(layout, c.threshold);
      words = bits.kept_words();
      pieces = bits.pieces();
      benchmark::DoNotOptimize(&bits);
    }
  }
  state.counters["Gvox/s"] = benchmark::Counter(static_cast<double>(volume.voxel_count()) * 1e-9,
                                                benchmark::Counter::kIsIterationInvariantRate);
  state.counters["kept_words"] = static_cast<double>(words);
  state.counters["pieces"] = static_cast<double>(pieces);
}

void add_statistics(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->ComputeStatistics("min", [](const std::vector<double>& v) {
        return *std::min_element(v.begin(), v.end());
      });
}

std::vector<Case> cases() {
  std::vector<Case> out;
  // The head of the fr_bits profile and two more views; spheres with an oblique view per major
  // axis and an axis view.
  for (const auto& [name, d] : std::vector<std::pair<std::string, IVec3>>{
           {"3,-5,2", {3, -5, 2}}, {"z-oblique", {300, -600, 1000}}, {"x-axis", {1, 0, 0}}}) {
    out.push_back({"head", 0, name, d, 40});
  }
  for (std::int64_t n : {128, 256, 512}) {
    for (const auto& [name, d] :
         std::vector<std::pair<std::string, IVec3>>{{"x-oblique", {-1000, 600, 300}},
                                                    {"y-oblique", {600, -1000, 300}},
                                                    {"z-oblique", {600, 300, -1000}},
                                                    {"z-axis", {0, 0, 1}}}) {
      out.push_back({"spheres", n, name, d, 1});
    }
  }
  return out;
}

const bool registered = [] {
  for (const Case& c : cases()) {
    const std::string where = fmt::format("{}/{}", case_name(c), c.view);
    for (const char* kernel : {"fr_bits", "fr_slice"}) {
      add_statistics(benchmark::RegisterBenchmark(
          fmt::format("bits/cast/{}/{}/t1/g4096", kernel, where).c_str(),
          [=](benchmark::State& s) { cast_benchmark(s, kernel, c, 1, 4096); }));
      if (c.n >= 256) {
        for (int threads : {1, 2}) {
          add_statistics(benchmark::RegisterBenchmark(
              fmt::format("bits/cast/{}/{}/t{}/g128", kernel, where, threads).c_str(),
              [=](benchmark::State& s) { cast_benchmark(s, kernel, c, threads, 128); }));
        }
      }
    }
    if (c.view == "z-oblique" || c.view == "3,-5,2") {
      for (const char* what : {"class", "threshold"}) {
        add_statistics(benchmark::RegisterBenchmark(
            fmt::format("bits/prepare/{}/{}", case_name(c), what).c_str(),
            [=](benchmark::State& s) { prepare_benchmark(s, c, what); }));
      }
    }
  }
  return true;
}();

}  // namespace
}  // namespace drc
