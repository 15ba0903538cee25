#include "harness/experiment/record.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/version.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <thread>

namespace drc {

double TimeSummary::median() const {
  if (seconds.empty()) return 0;
  std::vector<double> s = seconds;
  std::sort(s.begin(), s.end());
  const std::size_t n = s.size();
  return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}
double TimeSummary::min() const {
  return seconds.empty() ? 0 : *std::min_element(seconds.begin(), seconds.end());
}
double TimeSummary::max() const {
  return seconds.empty() ? 0 : *std::max_element(seconds.begin(), seconds.end());
}

nlohmann::json view_json(const View& v) {
  static constexpr const char* kAxis[] = {"x", "y", "z"};
  return {{"direction", v.direction()},
          {"major_axis", kAxis[v.major()]},
          {"w", v.w()},
          {"a1", v.a1()},
          {"a2", v.a2()},
          {"c", v.c()},
          {"k1_range", {v.k1_min(), v.k1_max()}},
          {"k2_range", {v.k2_min(), v.k2_max()}},
          {"spacing", v.spacing()},
          {"world_direction", v.world_direction()}};
}

nlohmann::json screen_json(const Screen& s) {
  // pitch, e1, e2 and origin are world quantities (units of the volume's spacing).
  return {{"width", s.width}, {"height", s.height}, {"pitch", s.pitch},
          {"e1", s.e1},       {"e2", s.e2},         {"origin", s.origin}};
}

nlohmann::json counters_json(const Counters& c) {
  nlohmann::json visits = {{"tested", c.voxels_tested},
                           {"proven_empty", c.voxels_proven_empty},
                           {"decided", c.voxels_decided()}};
  if (c.samples > 0 || c.voxel_reads > 0) {
    visits["samples"] = c.samples;
    visits["voxel_reads"] = c.voxel_reads;
  }
  return {{"rays",
           {{"rectangle", c.rays_rectangle}, {"crossing", c.rays_crossing}, {"hit", c.rays_hit}}},
          {"visits", visits}};
}

nlohmann::json time_json(const TimeSummary& t) {
  return {{"median_s", t.median()},
          {"min_s", t.min()},
          {"max_s", t.max()},
          {"repeat", t.seconds.size()},
          {"all_s", t.seconds}};
}

nlohmann::json frame_record(const FrameFacts& f) {
  const KernelInfo& kernel = *f.kernel;
  const RenderParams& p = f.params;
  nlohmann::json rec;
  rec["kernel"] = kernel.name;
  rec["source"] = f.source;
  rec["dims"] = f.dims;
  rec["volume"] = {{"dtype", dtype_name(f.dtype)}, {"load_s", f.load_s}};
  if (f.spacing) {
    rec["volume"]["spacing"] = *f.spacing;
    rec["volume"]["spacing_applied"] = f.spacing_applied;
    rec["volume"]["units"] = f.spacing_unit;
  }
  rec["view"] = view_json(*f.view);
  rec["view"]["label"] = f.view_label;
  if (f.angles)
    rec["view"]["angles"] = {{"azimuth", f.angles->first}, {"elevation", f.angles->second}};
  if (f.precision > 0) rec["precision"] = f.precision;
  rec["threads"] = f.threads;
  rec["threads_used"] = active_threads();
  rec["grain"] = f.parallel.grain;
  rec["partitioner"] = partitioner_name(f.parallel.partitioner);
  rec["threshold"] = p.threshold;
  rec["early_termination"] = p.early_termination;
  rec["skip"] = skip_name(p);
  if (kernel.reads & kReadsStep) rec["step"] = p.step;
  if (kernel.reads & kReadsRefine) rec["refine"] = p.refine;
  rec["screen"] = screen_json(*f.screen);
  rec["screen"]["supersample"] = f.supersample;
  if (!f.camera.is_null()) rec["camera"] = f.camera;
  rec["time"] = time_json(f.times);
  if (f.iterations > 0) rec["time"]["iterations"] = f.iterations;
  // What the frame simulated: the projection and only the stages that ran (each timed apart, as
  // of the last timed frame); a stage that was not requested has no entry.
  rec["effects"] = effects_json(p, f.effects, f.stages);
  if (kernel.computes_normals && p.projection == Projection::first_hit)
    rec["effects"]["normals"] = "kernel";
  rec["stages_s"] = stages_json(f.stages);
  if (f.prepare_s) rec["prepare_s"] = *f.prepare_s;
  rec["first_frame_s"] = f.first_frame_s;
  if (f.cast_s) rec["cast_s"] = *f.cast_s;
  const nlohmann::json counts = counters_json(f.counters);
  rec["rays"] = counts["rays"];
  rec["visits"] = counts["visits"];
  return rec;
}

namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto p = line.find(':');
      if (p != std::string::npos) return line.substr(p + 2);
    }
  }
  return "unknown";
}

nlohmann::json caches() {
  nlohmann::json out = nlohmann::json::object();
  const std::pair<const char*, int> levels[] = {{"L1d", _SC_LEVEL1_DCACHE_SIZE},
                                                {"L2", _SC_LEVEL2_CACHE_SIZE},
                                                {"L3", _SC_LEVEL3_CACHE_SIZE}};
  for (const auto& [name, key] : levels) {
    const long bytes = sysconf(key);
    if (bytes > 0) out[name] = fmt::format("{}K", bytes / 1024);
  }
  return out;
}

}  // namespace

nlohmann::json machine_context() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
#ifdef __VERSION__
  const char* compiler = "g++ " __VERSION__;
#else
  const char* compiler = "unknown";
#endif
#ifdef NDEBUG
  const char* build = "Release";
#else
  const char* build = "Debug";
#endif
  return {{"compiler", compiler},   {"build_type", build},
#ifdef DRC_CXX_FLAGS
          {"flags", DRC_CXX_FLAGS},
#endif
          {"cpu", cpu_model()},     {"cores", std::thread::hardware_concurrency()},
          {"caches", caches()},     {"tbb_version", TBB_VERSION_STRING},
          {"host", host},           {"date", date}};
}

}  // namespace drc
