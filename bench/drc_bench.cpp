// drc_bench — micro-benchmarks of the FR traversals (Google Benchmark).
//
//   loop/<kernel>/<scene>/<n>/<class>/<mode>   one kernel call on the whole (k1, k2) rectangle in
//       the benchmark thread (no oneTBB): the per-ray walk of fr_ray (fr-lines.md §2) or the
//       per-slice runs of fr_slice (§4), by direction class: major axis x, y or z; "axis"
//       (d = the axis), "shallow" (slopes ~0.15), "steep" (slopes ~0.9), "mirror" (steep with
//       negative components, folded into the layout). c60 at 128^3 and 256^3, first-hit and
//       visit-all.
//   frame/<scene>/<n>/<view>/<kernel>/grain<g>  the timed part of a frame as the harness runs it:
//       cast() over oneTBB capped at 1 thread, auto partitioner, prepared layout; c60, molecule,
//       spheres at 128^3, 256^3, 512^3, a view per major axis (axis-aligned and oblique); fr_ray
//       at the default grain 16, fr_slice at 16 and at 4096 (tiles = whole rows of the ray
//       image). They sit side by side so their ratios come from one run.
//   skip/<scene>/<n>/<view>/<mode>              fr_slice at grain 16 with empty-space skipping
//       off, bbox only, bricks only, both (the default): time, tests and voxels proven empty apart.
//   prepare/fr_slice/<scene>/<n>/<major>       building the slice layout (timed apart by the
//       harness too), 1 thread.
//   stream/<n>                                 the streaming-read bound: sum of the bytes of an
//       n^3 uint8 volume, one thread, wall-clock time (tools/performance.sh records it beside the
//       drc run sweeps as results/performance_stream.json).
// Counters: tests/s = voxel value tests (Counters::voxels_tested) per second; voxels/s = volume
// voxels per second (what the streaming bound is in). Every benchmark also reports a "min"
// statistic when run with --benchmark_repetitions: on a shared machine the minimum is the least
// disturbed estimate. Filter with --benchmark_filter=loop/ (or frame/, stream/, prepare/).
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "harness/core/screen.hpp"
#include "harness/experiment/provenance.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "kernels/kernels.hpp"

namespace drc {
namespace {

const Volume& scene_volume(const std::string& scene, std::int64_t n) {
  static std::map<std::string, std::unique_ptr<Volume>> cache;
  const std::string key = fmt::format("{}/{}", scene, n);
  auto& slot = cache[key];
  if (!slot) {
    const Dims dims{n, n, n};
    slot = std::make_unique<Volume>(voxelize(make_scene(scene, dims, 1), dims));
  }
  return *slot;
}

// The kernel's preparation for one (volume, view), kept while the same key is asked for (the
// benchmark library calls a benchmark function several times; only the last layout is kept, so
// 512^3 copies do not pile up).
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

struct DirectionClass {
  std::string name;
  IVec3 d;
};

// d along (major, the two others in index order) permuted onto the axes.
IVec3 place(int major, std::int64_t w, std::int64_t a1, std::int64_t a2) {
  IVec3 d{};
  const int y = major == 0 ? 1 : 0, z = major == 2 ? 1 : 2;
  d[major] = w;
  d[y] = a1;
  d[z] = a2;
  return d;
}

std::vector<DirectionClass> direction_classes() {
  std::vector<DirectionClass> out;
  const char* axis_name[3] = {"x", "y", "z"};
  for (int m = 0; m < 3; ++m) {
    const std::string a = axis_name[m];
    out.push_back({a + "-axis", place(m, 1000, 0, 0)});
    out.push_back({a + "-shallow", place(m, 1000, 150, 90)});
    out.push_back({a + "-steep", place(m, 1000, 930, 870)});
    out.push_back({a + "-mirror", place(m, -1000, 930, -870)});
  }
  return out;
}

std::vector<DirectionClass> frame_views() {
  std::vector<DirectionClass> out;
  const char* axis_name[3] = {"x", "y", "z"};
  for (int m = 0; m < 3; ++m) {
    out.push_back({std::string(axis_name[m]) + "-axis", place(m, 1000, 0, 0)});
    out.push_back({std::string(axis_name[m]) + "-oblique", place(m, -1000, 600, 300)});
  }
  return out;
}

void add_statistics(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics(
      "min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
}

void report(benchmark::State& state, const Counters& counters, const Volume& volume) {
  state.counters["tests/s"] = benchmark::Counter(static_cast<double>(counters.voxels_tested),
                                                 benchmark::Counter::kIsIterationInvariantRate);
  state.counters["voxels/s"] = benchmark::Counter(static_cast<double>(volume.voxel_count()),
                                                  benchmark::Counter::kIsIterationInvariantRate);
  state.counters["tests"] = static_cast<double>(counters.voxels_tested);
}

// One kernel call on the whole rectangle, in this thread.
void loop_benchmark(benchmark::State& state, const std::string& kernel_name,
                    const std::string& scene, std::int64_t n, IVec3 d, bool early) {
  const KernelInfo& kernel = find_kernel(kernel_name);
  const Volume& volume = scene_volume(scene, n);
  const View view(volume.dims(), d);
  const Screen screen = make_screen(view, 4);
  RenderParams params;
  params.threshold = 1;
  params.early_termination = early;
  const std::string key =
      fmt::format("{}/{}/{}/{},{},{}/{}", kernel_name, scene, n, d[0], d[1], d[2], early);
  const KernelInput in{volume, view, screen, params,
                       prepared_for(kernel, volume, view, params, key)};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
  const Tile all{view.k1_min(), view.k1_max() + 1, view.k2_min(), view.k2_max() + 1};
  Counters counters;
  for (auto _ : state) {
    counters = {};
    kernel.run(in, all, buffers, counters);
    benchmark::DoNotOptimize(frame.rays.depth.data());
    benchmark::ClobberMemory();
  }
  report(state, counters, volume);
}

// The timed part of a frame as the harness runs it: cast() over oneTBB at 1 thread.
void frame_benchmark(benchmark::State& state, const std::string& kernel_name,
                     const std::string& scene, std::int64_t n, IVec3 d, std::int64_t grain,
                     bool skip_bbox = true, bool skip_bricks = true) {
  const KernelInfo& kernel = find_kernel(kernel_name);
  const Volume& volume = scene_volume(scene, n);
  const View view(volume.dims(), d);
  const Screen screen = make_screen(view, 4);
  const ThreadLimit limit(1);
  RenderParams params;
  params.threshold = 1;
  params.skip_bbox = skip_bbox;
  params.skip_bricks = skip_bricks;
  const std::string key = fmt::format("{}/{}/{}/{},{},{}", kernel_name, scene, n, d[0], d[1], d[2]);
  const KernelInput in{volume, view, screen, params,
                       prepared_for(kernel, volume, view, params, key)};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
  Counters counters;
  ParallelOptions parallel;
  parallel.grain = grain;
  for (auto _ : state) {
    cast(kernel, in, parallel, buffers, counters);
    benchmark::DoNotOptimize(frame.rays.depth.data());
    benchmark::ClobberMemory();
  }
  report(state, counters, volume);
  state.counters["proven_empty"] = static_cast<double>(counters.voxels_proven_empty);
  state.counters["threads"] = active_threads();
}

void prepare_benchmark(benchmark::State& state, const std::string& scene, std::int64_t n, IVec3 d) {
  const KernelInfo& kernel = find_kernel("fr_slice");
  const Volume& volume = scene_volume(scene, n);
  const View view(volume.dims(), d);
  const ThreadLimit limit(1);
  const RenderParams params;
  for (auto _ : state) {
    std::shared_ptr<const void> prepared = prepare_kernel(kernel, volume, view, params);
    benchmark::DoNotOptimize(prepared.get());
  }
  state.counters["voxels/s"] = benchmark::Counter(static_cast<double>(volume.voxel_count()),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

// The bound every traversal of the volume is under: read each byte once, in order.
void stream_benchmark(benchmark::State& state, std::int64_t n) {
  const Volume& volume = scene_volume("c60", n);
  const std::uint8_t* bytes = volume.data<std::uint8_t>();
  const std::size_t count = volume.byte_size();
  for (auto _ : state) {
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < count; ++i) sum += bytes[i];
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(count));
  state.counters["voxels/s"] = benchmark::Counter(static_cast<double>(volume.voxel_count()),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

void register_all() {
  for (std::int64_t n : {128, 256}) {
    for (const DirectionClass& c : direction_classes()) {
      for (bool early : {true, false}) {
        for (const char* kernel : {"fr_ray", "fr_slice"}) {
          const std::string name = fmt::format("loop/{}/c60/{}/{}/{}", kernel, n, c.name,
                                               early ? "first-hit" : "visit-all");
          add_statistics(benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) {
                           loop_benchmark(s, kernel, "c60", n, c.d, early);
                         })->Unit(benchmark::kMillisecond));
        }
      }
    }
  }
  for (const char* scene : {"c60", "molecule", "spheres"}) {
    for (std::int64_t n : {128, 256, 512}) {
      for (const DirectionClass& v : frame_views()) {
        // fr_ray at the harness's default grain; fr_slice at the default and at a grain past the
        // rectangle (one tile per thread at 1 thread: whole rows of the ray image).
        const std::pair<const char*, std::int64_t> runs[] = {
            {"fr_ray", 16}, {"fr_slice", 16}, {"fr_slice", 4096}};
        for (const auto& [kernel, grain] : runs) {
          const std::string name =
              fmt::format("frame/{}/{}/{}/{}/grain{}", scene, n, v.name, kernel, grain);
          add_statistics(
              benchmark::RegisterBenchmark(
                  name.c_str(),
                  [=](benchmark::State& s) { frame_benchmark(s, kernel, scene, n, v.d, grain); })
                  ->Unit(benchmark::kMillisecond)
                  ->UseRealTime());
        }
      }
    }
  }
  // Empty-space skipping timed apart: fr_slice at grain 16 with each switch (the frame/ runs
  // above use the defaults, both on).
  //   skip/<scene>/<n>/<view>/<off|bbox|bricks|both>
  for (const char* scene : {"c60", "molecule", "spheres"}) {
    for (std::int64_t n : {256, 512}) {
      for (const DirectionClass& v : frame_views()) {
        const std::tuple<const char*, bool, bool> modes[] = {{"off", false, false},
                                                             {"bbox", true, false},
                                                             {"bricks", false, true},
                                                             {"both", true, true}};
        for (const auto& [mode, bbox, bricks] : modes) {
          const std::string name = fmt::format("skip/{}/{}/{}/{}", scene, n, v.name, mode);
          add_statistics(benchmark::RegisterBenchmark(name.c_str(),
                                                      [=](benchmark::State& s) {
                                                        frame_benchmark(s, "fr_slice", scene, n,
                                                                        v.d, 16, bbox, bricks);
                                                      })
                             ->Unit(benchmark::kMillisecond)
                             ->UseRealTime());
        }
      }
    }
  }
  for (std::int64_t n : {128, 256, 512}) {
    for (int m = 0; m < 3; ++m) {
      const std::string name = fmt::format("prepare/fr_slice/c60/{}/{}", n, "xyz"[m]);
      add_statistics(benchmark::RegisterBenchmark(name.c_str(),
                                                  [=](benchmark::State& s) {
                                                    prepare_benchmark(s, "c60", n,
                                                                      place(m, -1000, 600, 300));
                                                  })
                         ->Unit(benchmark::kMillisecond)
                         ->UseRealTime());
    }
  }
  for (std::int64_t n : {128, 256, 512}) {
    add_statistics(
        benchmark::RegisterBenchmark(fmt::format("stream/{}", n).c_str(),
                                     [=](benchmark::State& s) { stream_benchmark(s, n); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime());  // wall clock, as drc run times every frame
  }
}

}  // namespace
}  // namespace drc

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
#if defined(__AVX512BW__)
  benchmark::AddCustomContext("drc_simd", "avx512bw");
#elif defined(__AVX2__)
  benchmark::AddCustomContext("drc_simd", "avx2");
#else
  benchmark::AddCustomContext("drc_simd", "scalar");
#endif
  // Where the numbers were measured: the commit, dirty flag and drc's own build, beside
  // Google Benchmark's context (whose library_build_type is the Debian library's, not drc's).
  const nlohmann::json ctx = drc::run_context("drc_bench");
  for (const char* key : {"git_commit", "build_type", "flags", "compiler", "cpu"})
    if (ctx.contains(key))
      benchmark::AddCustomContext(std::string("drc_") + key, ctx[key].get<std::string>());
  benchmark::AddCustomContext("drc_git_dirty", ctx.value("git_dirty", false) ? "true" : "false");
  if (ctx.contains("git_diff_hash"))
    benchmark::AddCustomContext("drc_git_diff_hash", ctx["git_diff_hash"].get<std::string>());
  drc::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
