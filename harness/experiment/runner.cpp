#include "harness/experiment/runner.hpp"

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include "harness/experiment/output_guard.hpp"
#include "harness/experiment/provenance.hpp"
#include "harness/experiment/record.hpp"
#include "harness/experiment/resume.hpp"
#include "harness/experiment/stats.hpp"
#include "harness/io/image_io.hpp"
#include "harness/scenes/generators.hpp"
#include "harness/verify/ground_truth.hpp"
#include "harness/verify/metrics.hpp"
#include "harness/verify/verify_frame.hpp"

namespace drc {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Collects each repetition's wall-clock seconds per frame; Google Benchmark prints nothing.
class CollectingReporter : public benchmark::BenchmarkReporter {
 public:
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration) continue;
      if (r.error_occurred) {
        error = r.error_message;
        continue;
      }
      seconds.push_back(r.real_accumulated_time / static_cast<double>(r.iterations));
      iterations = r.iterations;
    }
  }
  std::vector<double> seconds;
  std::int64_t iterations = 0;
  std::string error;
};

void ensure_benchmark_initialized() {
  static bool done = false;
  if (done) return;
  done = true;
  static char name[] = "drc";
  static char* argv[] = {name, nullptr};
  int argc = 1;
  benchmark::Initialize(&argc, argv);
}

// The previous results file as parsed JSON (null if absent or unreadable): plan_resume decides
// what of it is reused.
json load_previous(const std::string& path) {
  std::ifstream in(path);
  if (!in) return json();
  try {
    json j = json::parse(in);
    return j.is_object() ? j : json();
  } catch (const json::exception&) {
    return json();
  }
}

// The timed trial of one case: batches of `repetitions` Google Benchmark repetitions until the
// 95 % interval of the median is within ci_fraction of it or max_repetitions samples are taken.
// With timing.rounds > 1 the run measures each case once per round (one batch, in config order),
// and the last round's trial adapts on the samples of every round.
struct TimedTrial {
  std::vector<double> seconds;
  std::int64_t iterations = 0;
  stats::Interval median_interval;
  bool settled = false;
};

// `carried`: the samples of the case's earlier rounds, counted with this trial's; `adapt` false
// takes exactly one batch (a round before the last).
template <class Frame>
TimedTrial timed_trial(const Case& c, const TimingSpec& timing, std::vector<double> carried,
                       bool adapt, Frame&& one_frame) {
  TimedTrial trial;
  trial.seconds = std::move(carried);
  int batch = timing.repetitions;
  while (batch > 0) {
    CollectingReporter reporter;
    benchmark::internal::Benchmark* bench =
        benchmark::RegisterBenchmark(c.id.c_str(), [&](benchmark::State& state) {
          for (auto _ : state) one_frame();
        });
    bench->UseRealTime()->Repetitions(batch)->Unit(benchmark::kMillisecond);
    if (timing.min_time_s > 0) {
      bench->MinTime(timing.min_time_s)->MinWarmUpTime(timing.warmup_s);
    } else {
      bench->Iterations(timing.iterations);
    }
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::ClearRegisteredBenchmarks();
    if (!reporter.error.empty() || reporter.seconds.empty()) {
      throw std::runtime_error(fmt::format("case {}: benchmark failed: {}", c.id, reporter.error));
    }
    trial.seconds.insert(trial.seconds.end(), reporter.seconds.begin(), reporter.seconds.end());
    trial.iterations = reporter.iterations;
    trial.median_interval = stats::median_interval(trial.seconds);
    const double m = stats::median(trial.seconds);
    const double half = std::max(m - trial.median_interval.lo, trial.median_interval.hi - m);
    trial.settled = m > 0 && half <= timing.ci_fraction * m;
    const int taken = static_cast<int>(trial.seconds.size());
    batch =
        trial.settled || !adapt ? 0 : std::min(timing.repetitions, timing.max_repetitions - taken);
  }
  return trial;
}

std::string safe_file_name(const std::string& id) {
  std::string s;
  for (char c : id)
    s += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.') ? c : '_';
  return s;
}

// The analytic truth on the base screen: closed-form hits for scenes with primitives, the
// analytic Marschner-Lobb field for that generator; nothing for other volumes. Cached: the same
// (scene, dims, view, screen) recurs across kernels.
std::optional<ScreenImage> truth_for(const SceneSetup& setup, const LoadedVolume& loaded,
                                     const View& view, const Screen& screen, double threshold) {
  static std::map<std::string, ScreenImage> cache;
  const IVec3& d = view.direction();
  const Dims& n = view.dims();
  const std::string key =
      fmt::format("{}|{}|{}x{}x{}|{},{},{}|{}|{}", setup.label, setup.source.seed, n[0], n[1], n[2],
                  d[0], d[1], d[2], screen.width, threshold);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  std::optional<ScreenImage> truth;
  if (loaded.scene) {
    truth = ground_truth(*loaded.scene, view, screen, threshold);
  } else if (setup.source.scene == "marschner_lobb" && setup.source.params.empty()) {
    auto f = [&](const Vec3& p) {
      const Vec3 q = marschner_lobb_coords(n, p);
      return marschner_lobb(q[0], q[1], q[2]);
    };
    truth = ground_truth_field(f, threshold, view, screen, 0.05);
  }
  if (truth) {
    if (cache.size() > 64) cache.clear();
    cache[key] = *truth;
  }
  return truth;
}

}  // namespace

ScreenImage box_downsample(const ScreenImage& fine, int s) {
  ScreenImage out;
  out.reset(fine.width / s, fine.height / s);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      int hits = 0;
      double depth = 0, value = 0, shade = 0, rgb[3] = {0, 0, 0};
      Vec3 n{0, 0, 0};
      for (int dy = 0; dy < s; ++dy) {
        for (int dx = 0; dx < s; ++dx) {
          const std::size_t i = fine.at(x * s + dx, y * s + dy);
          shade += fine.shade[i];
          if (!fine.rgb.empty()) {
            for (int a = 0; a < 3; ++a) rgb[a] += fine.rgb[3 * i + a];
          }
          if (!fine.hit[i]) continue;
          ++hits;
          depth += fine.depth[i];
          value += fine.value[i];
          for (int a = 0; a < 3; ++a) n[a] += fine.normal[3 * i + a];
        }
      }
      const std::size_t o = out.at(x, y);
      out.shade[o] = static_cast<float>(shade / (s * s));
      if (!fine.rgb.empty()) {  // composite colour, box filtered like the shade
        if (out.rgb.empty()) out.rgb.assign(3 * out.shade.size(), 0.0f);
        for (int a = 0; a < 3; ++a) out.rgb[3 * o + a] = static_cast<float>(rgb[a] / (s * s));
      }
      if (2 * hits < s * s) continue;
      out.hit[o] = 1;
      out.depth[o] = static_cast<float>(depth / hits);
      out.value[o] = static_cast<float>(value / hits);
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (int a = 0; a < 3; ++a)
        out.normal[3 * o + a] = len > 0 ? static_cast<float>(n[a] / len) : 0.0f;
    }
  }
  return out;
}

void check_output_writable(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  try {
    AtomicFile probe(path);  // the checks of every output, and a temporary made and removed
  } catch (const WriteError& e) {
    throw ConfigError("/output", e.what());
  }
}

// The accuracy block of a case's record: its image against the scene's analytic truth (and the
// difference image when the config keeps images).
void add_accuracy(json& rec, const Config& config, const Case& c, const SceneSetup& scene,
                  const LoadedVolume& loaded, const View& view, const Screen& base_screen,
                  const ScreenImage& final_image) {
  const std::optional<ScreenImage> truth =
      truth_for(scene, loaded, view, base_screen, c.params.threshold);
  if (!truth) {
    rec["accuracy"] = {{"skipped", "no analytic truth for this scene"}};
    return;
  }
  rec["accuracy"] = metrics_json(compare_to_truth(final_image, *truth));
  if (!config.images_dir.empty()) {
    const std::string png =
        (std::filesystem::path(config.images_dir) / (safe_file_name(c.id) + "_diff.png")).string();
    write_png(png, Image8{truth->width, truth->height, 3, difference_rgb(final_image, *truth)});
    rec["images"]["difference"] = png;
  }
}

// The facts of a case's record that its config fixes (the measured ones are the caller's).
FrameFacts case_facts(const Case& c, const SceneSetup& scene, const Volume& volume,
                      const View& view, const Screen& base_screen) {
  FrameFacts facts;
  facts.kernel = &find_kernel(c.kernel);
  VolumeSource described = scene.source;
  if (!scene.has_fixed_dims) described.dims = c.dims;
  facts.source = described.describe();
  facts.dims = volume.dims();
  facts.dtype = volume.dtype();
  facts.view = &view;
  facts.view_label = c.view.label;
  if (c.view.quantize) facts.precision = c.precision;
  facts.threads = c.threads;
  facts.effects = c.effects;
  facts.screen = &base_screen;
  facts.supersample = c.supersample;
  return facts;
}

// What a case's earlier rounds leave for its next: their samples, the first round's preparation,
// first frame and machine state, and the 1-minute load before each round's trial.
struct CaseRounds {
  std::vector<double> seconds, cast_seconds;
  std::optional<NoiseProbe> before;
  double prepare_s = 0, first_frame_s = 0;
  bool prepared_reused = false, busy = false;
  std::string prepared_by;
  std::vector<double> loads;
};

// One measured case: its record (all but the context index) and what the progress line and the
// summary need; in a round before the last only the times and the load.
struct MeasuredCase {
  json record;
  bool noisy = false, busy = false, verify_failed = false;
  double load = 0, median_s = 0;
  std::pair<double, double> interval{0, 0};
  std::size_t samples = 0;
};

// Prepares, renders a first frame, times the trial (Google Benchmark owns the loop; the machine's
// state around it is recorded), then accuracy, verification and images, untimed. A round before
// the last (`last` false) stops after the trial and leaves its samples in `rounds`.
MeasuredCase measure_case(const Config& config, const Case& c, const SceneSetup& scene,
                          const LoadedVolume& loaded, double load_s, bool quiet, bool& warned_busy,
                          PreparedCache& cache, std::string& prepared_by, CaseRounds& rounds,
                          bool last) {
  MeasuredCase out;
  const Volume& volume = loaded.volume;
  const KernelInfo& kernel = find_kernel(c.kernel);
  const Vec3 spacing = loaded.render_spacing();
  const IVec3 dir = grid_direction(c.direction(), spacing, c.precision);
  const View view(volume.dims(), dir, spacing);
  const Screen base_screen = make_screen(view, c.size);
  const Screen screen =
      c.supersample > 1 ? make_screen(view, base_screen.width * c.supersample) : base_screen;
  const ThreadLimit limit(c.threads);
  ParallelOptions parallel;
  parallel.grain = c.grain;
  parallel.partitioner = c.partitioner;

  RenderParams params = c.params;
  complete_params(params, volume);  // composite's default transfer function needs the volume
  check_kernel_projection(kernel, params);
  // The kernel's preparation, kept across cases of this volume while it serves them (a view of
  // the same class; PreparedCache): a reused one costs nothing and the record names the case that
  // made it.
  auto t0 = Clock::now();
  std::shared_ptr<const void> prepared = cache.get(kernel, volume, view, params);
  const double prepare_s = cache.reused() ? 0.0 : seconds_since(t0);
  if (!cache.reused()) prepared_by = c.id;
  const KernelInput in{volume, view, screen, params, prepared.get()};

  // One frame: cast, the chosen image stages, and the box filter of supersampled pixels.
  Frame frame;
  ScreenImage shown;
  StageTimes stages;
  std::vector<double> cast_seconds;  // the cast of every frame, apart from the image stages
  auto frame_of = [&](const KernelInput& input) {
    prepare_frame(kernel, input, frame);  // the buffers of the case's projection
    FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
    const auto t_cast = Clock::now();
    cast(kernel, input, parallel, buffers, frame.counters);
    cast_seconds.push_back(seconds_since(t_cast));
    finish_screen(kernel, input, frame, c.effects, &stages);
    if (c.supersample > 1) shown = box_downsample(frame.screen, c.supersample);
  };
  auto one_frame = [&]() { frame_of(in); };
  t0 = Clock::now();
  one_frame();
  const double first_frame_s = seconds_since(t0);
  cast_seconds = std::move(rounds.cast_seconds);  // earlier rounds' casts, then this round's
  const bool first_round = !rounds.before.has_value();

  // The timed trial: Google Benchmark owns the loop; the machine's state around it is recorded.
  const NoiseProbe before = NoiseProbe::now();
  if (before.busy() && !warned_busy && !quiet) {
    std::fprintf(stderr,
                 "drc: warning: the machine is busy (load %.1f on %u cores): timings may be "
                 "noisy (each record's noise block has the load)\n",
                 before.load[0], std::thread::hardware_concurrency());
    warned_busy = true;
  }
  const TimedTrial trial = timed_trial(c, config.timing, std::move(rounds.seconds), last, [&] {
    one_frame();
    benchmark::DoNotOptimize(frame.counters);
  });
  const NoiseProbe after = NoiseProbe::now();
  if (first_round) {
    rounds.before = before;
    rounds.prepare_s = prepare_s;
    rounds.first_frame_s = first_frame_s;
    rounds.prepared_reused = cache.reused();
    rounds.prepared_by = prepared_by;
  }
  rounds.busy = rounds.busy || before.busy() || after.busy();
  rounds.loads.push_back(before.load[0]);
  TimeSummary times{trial.seconds};
  out.noisy = !trial.settled;
  out.busy = rounds.busy;
  out.load = after.load[0];
  out.median_s = times.median();
  out.interval = {trial.median_interval.lo, trial.median_interval.hi};
  out.samples = trial.seconds.size();
  if (!last) {
    rounds.seconds = trial.seconds;
    rounds.cast_seconds = std::move(cast_seconds);
    return out;
  }

  FrameFacts facts = case_facts(c, scene, volume, view, base_screen);
  facts.load_s = load_s;
  facts.parallel = parallel;
  facts.params = params;
  facts.times = times;
  facts.iterations = trial.iterations;
  facts.stages = stages;
  facts.prepare_s = rounds.prepare_s;
  facts.first_frame_s = rounds.first_frame_s;
  // The cast alone (median over the timed frames); time - cast_s is the image stages' share.
  facts.cast_s = TimeSummary{cast_seconds}.median();
  facts.counters = frame.counters;
  json& rec = out.record;
  rec = frame_record(facts);
  rec["id"] = c.id;
  rec["scene"] = scene.label;
  rec["time"]["median_ci_s"] = {trial.median_interval.lo, trial.median_interval.hi};
  rec["time"]["ci_coverage"] = trial.median_interval.coverage;
  rec["noisy"] = !trial.settled;
  rec["noise"] = noise_json(*rounds.before, after);
  if (config.timing.rounds > 1) {
    rec["time"]["rounds"] = config.timing.rounds;
    rec["noise"]["busy"] = rounds.busy;
    rec["noise"]["load_by_round"] = rounds.loads;
  }
  if (kernel.prepare != nullptr) {
    rec["prepared"] = {{"reused", rounds.prepared_reused}, {"by_case", rounds.prepared_by}};
  }
  rec["case"] = resolved_case(config, c);
  const ScreenImage& final_image = c.supersample > 1 ? shown : frame.screen;
  if (config.accuracy) add_accuracy(rec, config, c, scene, loaded, view, base_screen, final_image);

  if (config.verify && volume.voxel_count() <= config.verify_max_voxels) {
    const FrameVerdict verdict = verify_frame(kernel, in, parallel, &frame);
    add_verdict(rec, verdict);
    out.verify_failed = !verdict.ok;
  } else {
    add_no_verdict(rec, config.verify ? "volume above verify_max_voxels" : "");
  }
  if (!config.images_dir.empty()) {
    const std::string png =
        (std::filesystem::path(config.images_dir) / (safe_file_name(c.id) + ".png")).string();
    write_png(png, projection_image(final_image));
    rec["images"]["shade"] = png;
  }
  if (config.timing.threshold_change != 0 && kernel.prepare != nullptr) {
    // The first image after a threshold change, as a viewer sees it: the kernel's preparation
    // for the case's view at threshold + change is kept (untimed), then the case's threshold
    // takes what the kernel can keep of it (PreparedCache: served as it is, built from it, or
    // prepared anew) and renders one frame into the kept buffers. The case's own object goes
    // first, so that no more than the kernel's own two copies are alive at once.
    prepared.reset();
    cache.clear();
    RenderParams from = params;
    from.threshold = params.threshold + config.timing.threshold_change;
    (void)cache.get(kernel, volume, view, from);
    auto t_change = Clock::now();
    const std::shared_ptr<const void> changed = cache.get(kernel, volume, view, params);
    const double change_prepare_s = cache.reused() ? 0.0 : seconds_since(t_change);
    const char* how = cache.reused() ? "served" : cache.derived() ? "derived" : "prepared";
    t_change = Clock::now();
    frame_of(KernelInput{volume, view, screen, params, changed.get()});
    rec["threshold_change"] = {{"from", from.threshold},
                               {"prepare", how},
                               {"prepare_s", change_prepare_s},
                               {"first_frame_s", seconds_since(t_change)}};
    prepared_by = c.id;  // the cache now holds the case's threshold, made here
  }
  return out;
}

RunSummary run_experiment(const Config& config, const RunOptions& options) {
  ensure_benchmark_initialized();
  check_output_writable(config.output);
  if (!config.images_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(config.images_dir, ec);
    if (ec) throw ConfigError("/images", fmt::format("cannot create '{}'", config.images_dir));
  }
  RunSummary summary;
  summary.total = config.cases.size();

  // What is reused and why the rest is measured (harness/experiment/resume.hpp).
  const json context = run_context(options.command_line);
  // drc run owns only its own results (harness/experiment/output_guard.hpp): a file there that is
  // not this experiment's results is refused (checked before the lock, so a refusal leaves no lock
  // file), then one run at a time holds the output until this function returns.
  read_own_results(config.output, config.experiment, options.force);
  const OutputLock lock(config.output);
  remove_stale_temporaries(config.output);  // what a killed run of this output left
  const ResumePlan plan = plan_resume(config, load_previous(config.output), context, options.force);
  summary.reuse_summary = plan.summary();
  if (!options.quiet) {
    std::fprintf(stderr, "drc run: %zu cases: %s\n", config.cases.size(), plan.summary().c_str());
  }
  json results = {{"schema_version", kResultsSchemaVersion},
                  {"experiment", config.experiment},
                  {"config", config.source},
                  {"contexts", json::array()},
                  {"cases", json::array()}};
  if (!options.shard.is_null()) results["shard"] = options.shard;
  auto write_results = [&](const std::vector<json>& records) {
    results["cases"] = records;
    write_text_atomic(config.output, results.dump(1) + "\n");
  };

  std::vector<json> records;
  // Keep the order of the config; reused records keep their own context.
  std::optional<std::pair<std::size_t, Dims>> loaded_key;
  LoadedVolume loaded;
  double load_s = 0;
  const auto t_start = Clock::now();
  const std::size_t to_run = plan.to_measure;
  bool warned_busy = false;
  PreparedCache cache;      // the kernel's preparation, kept while it serves the next case
  std::string prepared_by;  // the case whose preparation the cache holds

  // timing.rounds > 1: every case to measure takes one batch per round, in config order, and its
  // record is made in the last round from the samples of all of them (CaseRounds), so that each
  // case's interval spans the whole run's drift instead of one stretch of it. Records are written
  // in the last round only: a run stopped before it keeps only the reused records.
  const int round_count = config.timing.rounds;
  std::vector<CaseRounds> carried(config.cases.size());
  const std::size_t units = to_run * static_cast<std::size_t>(round_count);
  std::size_t done = 0;
  for (int round = 1; round <= round_count; ++round) {
    const bool last = round == round_count;
    for (std::size_t ci = 0; ci < config.cases.size(); ++ci) {
      const Case& c = config.cases[ci];
      if (!plan.reuse[ci].is_null()) {
        if (!last) continue;
        json rec = plan.reuse[ci];
        rec["context"] = context_index(results["contexts"], plan.reuse_context[ci]);
        records.push_back(std::move(rec));
        ++summary.skipped;
        continue;
      }
      if (options.stop != nullptr && options.stop->load()) {
        summary.interrupted = true;  // keep going only to carry over finished cases
        continue;
      }
      const SceneSetup& scene = config.scenes[c.scene];
      if (!loaded_key || loaded_key->first != c.scene || loaded_key->second != c.dims) {
        VolumeSource src = scene.source;
        if (!scene.has_fixed_dims) src.dims = c.dims;
        const auto t0 = Clock::now();
        cache.clear();  // before the volume it was made for goes
        loaded = load_volume(src);
        load_s = seconds_since(t0);
        loaded_key = {c.scene, c.dims};
      }
      const MeasuredCase m = measure_case(config, c, scene, loaded, load_s, options.quiet,
                                          warned_busy, cache, prepared_by, carried[ci], last);
      ++done;
      if (last) {
        json rec = m.record;
        rec["context"] = context_index(results["contexts"], context);
        if (m.noisy) ++summary.noisy;
        if (m.busy) ++summary.busy;
        if (m.verify_failed) ++summary.verify_failures;
        records.push_back(rec);
        ++summary.ran;
        write_results(records);
        carried[ci] = CaseRounds{};
      }
      if (!options.quiet) {
        const double el = seconds_since(t_start);
        const std::string pass =
            round_count > 1 ? fmt::format("round {}/{} ", round, round_count) : std::string();
        std::fprintf(stderr,
                     "%s[%zu/%zu] %s  median %.3f ms [%.3f, %.3f] n=%zu%s  load %.1f  (%.0f s "
                     "elapsed, ~%.0f s left)\n",
                     pass.c_str(), ci + 1, config.cases.size(), c.id.c_str(), 1e3 * m.median_s,
                     1e3 * m.interval.first, 1e3 * m.interval.second, m.samples,
                     last && m.noisy ? " noisy" : "", m.load, el,
                     el / static_cast<double>(done) * static_cast<double>(units - done));
      }
    }
  }
  write_results(records);
  return summary;
}

}  // namespace drc
