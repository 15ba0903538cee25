// The image stages beside the cast, before and after (registered next to bench/drc_bench.cpp's
// benchmarks; filter with --benchmark_filter='^stages/' and interleave with
// --benchmark_enable_random_interleaving=true):
//
//   stages/<volume>/cast                     prepare_frame + the fr_slice cast, 1 thread, prepared
//   stages/<volume>/<impl>/<effects>         the image stages alone on that cast's frame: impl
//       "reference" is the per-pixel serial code they replaced (tests/support/reference_stages.hpp,
//       on a cleared screen as its frame had), "stages" is harness/render/stages.cpp
//
// Volumes: the MRI head (configs/volumes/brainsmall.nhdr, 128x128x84, threshold 40, direction
// 3,-5,2: issue 17's profile; skipped where VolPack's examples are not installed) and c60 at
// 128^3 and 256^3 (direction -1000,600,300, threshold 1). Screen: one pixel per voxel of the
// diagonal, as drc render. Counters: pixels, rays (the rectangle), ns_per_pixel of the stages,
// and for "stages" each pass's ns per pixel (normals per ray) from the recorded stage times.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "harness/core/screen.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "tests/support/reference_stages.hpp"

namespace drc {
namespace {

struct Subject {
  std::unique_ptr<Volume> volume;
  std::unique_ptr<View> view;
  Screen screen;
  RenderParams params;
  std::shared_ptr<const void> prepared;
};

const KernelInfo& cast_kernel() {
  return find_kernel("fr_slice");
}

// The volume, view and prepared layout of one subject, made once.
Subject* subject(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Subject>> cache;
  auto& slot = cache[name];
  if (slot) return slot.get();
  auto s = std::make_unique<Subject>();
  IVec3 d{-1000, 600, 300};
  if (name == "head") {
    const std::string path = std::string(DRC_SOURCE_DIR) + "/configs/volumes/brainsmall.nhdr";
    VolumeSource src;
    src.file = path;
    try {
      s->volume = std::make_unique<Volume>(load_volume(src).volume);
    } catch (const std::exception&) {
      return nullptr;  // VolPack's example data not installed
    }
    s->params.threshold = 40;
    d = {3, -5, 2};
  } else {
    const std::int64_t n = name == "c60_256" ? 256 : 128;
    const Dims dims{n, n, n};
    s->volume = std::make_unique<Volume>(voxelize(make_scene("c60", dims, 1), dims));
    s->params.threshold = 1;
  }
  s->view = std::make_unique<View>(s->volume->dims(), d);
  s->screen = make_screen(*s->view, 0);
  s->prepared = prepare_kernel(cast_kernel(), *s->volume, *s->view, s->params);
  slot = std::move(s);
  return slot.get();
}

KernelInput input_of(const Subject& s) {
  return {*s.volume, *s.view, s.screen, s.params, s.prepared.get()};
}

void bench_cast(benchmark::State& state, const std::string& name) {
  const Subject* s = subject(name);
  if (s == nullptr) return state.SkipWithError("no volume");
  const ThreadLimit limit(1);
  const KernelInput in = input_of(*s);
  Frame frame;
  for (auto _ : state) {
    prepare_frame(cast_kernel(), in, frame);
    FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
    cast(cast_kernel(), in, {}, buffers, frame.counters);
    benchmark::DoNotOptimize(frame.rays.depth.data());
  }
  state.counters["pixels"] = static_cast<double>(s->screen.width) * s->screen.height;
  state.counters["rays"] = static_cast<double>(s->view->ray_count());
}

void bench_stages(benchmark::State& state, const std::string& name, bool reference,
                  const ImageEffects& fx) {
  const Subject* s = subject(name);
  if (s == nullptr) return state.SkipWithError("no volume");
  const ThreadLimit limit(1);
  const KernelInput in = input_of(*s);
  Frame frame;
  render_frame(cast_kernel(), in, {}, frame, nullptr, fx);
  StageTimes sum, t;
  for (auto _ : state) {
    if (reference) {
      frame.screen.reset(s->screen.width, s->screen.height);  // as its prepare_frame did
      reference::finish_screen(cast_kernel(), in, frame, fx, &t);
    } else {
      finish_screen(cast_kernel(), in, frame, fx, &t);
    }
    sum.normals_s += t.normals_s;
    sum.warp_s += t.warp_s;
    sum.shade_s += t.shade_s;
    benchmark::DoNotOptimize(frame.screen.shade.data());
    benchmark::ClobberMemory();
  }
  const double pixels = static_cast<double>(s->screen.width) * s->screen.height;
  const double rays = static_cast<double>(s->view->ray_count());
  const auto frames = static_cast<double>(state.iterations());
  state.counters["pixels"] = pixels;
  state.counters["rays"] = rays;
  state.counters["normals_ns_per_ray"] = 1e9 * sum.normals_s / frames / rays;
  state.counters["warp_ns_per_pixel"] = 1e9 * sum.warp_s / frames / pixels;
  state.counters["shade_ns_per_pixel"] = 1e9 * sum.shade_s / frames / pixels;
  state.counters["ns_per_pixel"] = benchmark::Counter(
      pixels, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

const bool registered = [] {
  const std::pair<const char*, ImageEffects> sets[] = {
      {"forward+lambert", {NormalMode::zbuffer_forward, Warp::nearest, Shading::lambert}},
      {"central+lambert", {NormalMode::zbuffer_central, Warp::nearest, Shading::lambert}},
      {"none", {NormalMode::none, Warp::nearest, Shading::none}},
      {"forward+lambert/bilinear", {NormalMode::zbuffer_forward, Warp::bilinear, Shading::lambert}},
  };
  auto style = [](benchmark::internal::Benchmark* b) {
    b->Unit(benchmark::kMicrosecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);
    b->ComputeStatistics(
        "min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
  };
  for (const char* name : {"head", "c60_128", "c60_256"}) {
    style(benchmark::RegisterBenchmark(fmt::format("stages/{}/cast", name).c_str(),
                                       [=](benchmark::State& s) { bench_cast(s, name); }));
    for (const auto& [label, fx] : sets) {
      for (bool reference : {true, false}) {
        style(benchmark::RegisterBenchmark(
            fmt::format("stages/{}/{}/{}", name, reference ? "reference" : "stages", label).c_str(),
            [=](benchmark::State& s) { bench_stages(s, name, reference, fx); }));
      }
    }
  }
  return true;
}();

}  // namespace
}  // namespace drc
