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
          {"k2_range", {v.k2_min(), v.k2_max()}}};
}

nlohmann::json screen_json(const Screen& s) {
  return {{"width", s.width}, {"height", s.height}, {"pitch", s.pitch}, {"e1", s.e1}, {"e2", s.e2}};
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

namespace {
nlohmann::json histogram_json(const std::array<std::uint64_t, 4>& h) {
  return {{"0", h[0]}, {"1", h[1]}, {"2", h[2]}, {"3+", h[3]}};
}
}  // namespace

void add_verification(nlohmann::json& visits, const VisitReport& r, bool early_termination) {
  // What the per-voxel histogram counts: voxel tests, or (kernels that test none) field samples
  // by the voxel that contains them.
  const bool sampled = visits.value("tested", std::uint64_t{0}) == 0 &&
                       visits.value("samples", std::uint64_t{0}) > 0;
  visits["histogram_of"] = sampled ? "samples" : "tests";
  visits["histogram"] = histogram_json(r.histogram);
  if (r.skipped > 0) {
    visits["decided_histogram"] = histogram_json(r.decided_histogram);
    visits["proven_empty_checked"] = r.skipped;  // voxels proven empty, each decided once
  }
  if (r.checked_fr) {
    // The verdict's name says the set it covers and the contract it was held to.
    const std::string set = r.covered_set();
    if (r.visit_all) {
      visits[set + "_exactly_once"] = r.exactly_once;
    } else {
      visits[set + "_front_set_exact"] = r.front_set_exact;
    }
    (void)early_termination;
    visits["ray_image_exact"] = r.image_exact;
    visits["verified"] = r.ok();
    if (!r.first_bad.empty()) visits["first_failure"] = r.first_bad;
  }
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
