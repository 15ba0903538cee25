// Effects on demand (a stage runs only when asked for), measured: a whole frame (cast + the image
// stages it asked for) of fr_ray at 1 thread with the stages on and off, so that "a stage not
// requested costs nothing" is a figure: first_hit with normals + Lambert, with normals but no
// shading, and with neither (the warp only), and the other projections with their default stages.
// Registered at static initialization next to bench/drc_bench.cpp's benchmarks; filter with
//   build/bench/drc_bench --benchmark_filter='^effects/'
//   --benchmark_enable_random_interleaving=true
// tools/effects_bench.sh runs it into results/effects_bench.{json,md}.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"

namespace drc {
namespace {

struct StageSet {
  const char* name;
  Projection projection;
  ImageEffects effects;
};

const StageSet kStageSets[] = {
    {"first_hit/normals+lambert",
     Projection::first_hit,
     {NormalMode::zbuffer_forward, Warp::nearest, Shading::lambert}},
    {"first_hit/normals",
     Projection::first_hit,
     {NormalMode::zbuffer_forward, Warp::nearest, Shading::none}},
    {"first_hit/none", Projection::first_hit, {NormalMode::none, Warp::nearest, Shading::none}},
    {"mip/grey", Projection::mip, default_effects(Projection::mip)},
    {"xray/grey", Projection::xray, default_effects(Projection::xray)},
};

const Volume& effects_volume(const std::string& scene, std::int64_t n) {
  static std::map<std::string, std::unique_ptr<Volume>> cache;
  auto& slot = cache[fmt::format("{}/{}", scene, n)];
  if (!slot) {
    const Dims dims{n, n, n};
    slot = std::make_unique<Volume>(voxelize(make_scene(scene, dims, 1), dims));
  }
  return *slot;
}

// `stages_only`: the cast runs once before the loop and only finish_screen is timed (the stages'
// own cost, free of the cast's noise); otherwise the whole frame as drc render times it.
void effects_frame(benchmark::State& state, const std::string& scene, std::int64_t n,
                   const StageSet& set, bool stages_only) {
  const KernelInfo& kernel = find_kernel("fr_ray");
  const Volume& volume = effects_volume(scene, n);
  const View view(volume.dims(), IVec3{-1000, 600, 300});
  const Screen screen = make_screen(view, 0);  // one pixel per voxel of the diagonal, as drc render
  const ThreadLimit limit(1);
  RenderParams params;
  params.threshold = 1;
  params.projection = set.projection;
  const KernelInput in{volume, view, screen, params, nullptr};
  const ParallelOptions parallel;
  Frame frame;
  render_frame(kernel, in, parallel, frame, nullptr, set.effects);
  double normals_runs = 0, shade_runs = 0;
  for (auto _ : state) {
    StageTimes t;
    if (stages_only) {
      finish_screen(kernel, in, frame, set.effects, &t);
    } else {
      render_frame(kernel, in, parallel, frame, nullptr, set.effects, &t);
    }
    normals_runs += t.normals_ran ? 1 : 0;
    shade_runs += t.shade_ran ? 1 : 0;
    benchmark::DoNotOptimize(frame.screen.shade.data());
    benchmark::ClobberMemory();
  }
  // How often each stage ran per frame, from the recorded stage times (0 for those not asked for).
  const auto frames = static_cast<double>(state.iterations());
  state.counters["normals_runs"] = normals_runs / frames;
  state.counters["shade_runs"] = shade_runs / frames;
  state.counters["pixels"] = static_cast<double>(screen.width) * screen.height;
}

const bool registered = [] {
  for (const char* scene : {"c60", "molecule"}) {
    for (std::int64_t n : {128, 256}) {
      for (const StageSet& set : kStageSets) {
        for (bool stages_only : {false, true}) {
          benchmark::RegisterBenchmark(
              fmt::format("effects/{}/{}/fr_ray/{}/{}", scene, n, stages_only ? "stages" : "frame",
                          set.name)
                  .c_str(),
              [=](benchmark::State& s) { effects_frame(s, scene, n, set, stages_only); })
              ->Unit(benchmark::kMillisecond)
              ->UseRealTime()
              ->Repetitions(9)
              ->ComputeStatistics("min",
                                  [](const std::vector<double>& v) {
                                    return *std::min_element(v.begin(), v.end());
                                  })
              ->ReportAggregatesOnly(true);
        }
      }
    }
  }
  return true;
}();

}  // namespace
}  // namespace drc
