#include "harness/verify/hard_cases.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/task_arena.h>
#include <oneapi/tbb/task_scheduler_observer.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cfenv>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>

#include "harness/core/screen.hpp"
#include "harness/io/json_reader.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/pixel_verify.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"

namespace drc {

namespace {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Config: a strict reader (every key must be read, else ConfigError with its path).

using Obj = JsonObject;  // harness/io/json_reader.hpp

const json& get_array(const json& v, const std::string& path, std::size_t size = 0) {
  if (!v.is_array()) throw ConfigError(path, "expected a list, got " + v.dump());
  if (size != 0 && v.size() != size)
    throw ConfigError(path, fmt::format("expected {} entries", size));
  return v;
}
IVec3 get_ivec3(const json& v, const std::string& path) {
  get_array(v, path, 3);
  return {get_int(v[0], path + "/0"), get_int(v[1], path + "/1"), get_int(v[2], path + "/2")};
}
Vec3 get_vec3(const json& v, const std::string& path) {
  get_array(v, path, 3);
  return {get_number(v[0], path + "/0"), get_number(v[1], path + "/1"),
          get_number(v[2], path + "/2")};
}

std::vector<IVec3> signed_permutations(const IVec3& m) {
  static constexpr int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                      {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::vector<IVec3> out;
  std::set<IVec3> seen;
  for (const auto& perm : kPerm) {
    for (int signs = 0; signs < 8; ++signs) {
      IVec3 d{};
      for (int k = 0; k < 3; ++k) d[perm[k]] = ((signs >> k) & 1) ? -m[k] : m[k];
      if (seen.insert(d).second) out.push_back(d);
    }
  }
  return out;
}

HardVolumeSpec read_volume(const json& v, const std::string& path, const Dims& dims) {
  Obj o(v, path);
  HardVolumeSpec s;
  s.kind = get_string(o.at("kind"), o.path("kind"));
  if (s.kind == "random") {
    s.fill = get_number(o.at("fill"), o.path("fill"));
    if (s.fill < 0 || s.fill > 1) throw ConfigError(o.path("fill"), "fill must be in [0, 1]");
    s.seed = static_cast<std::uint64_t>(get_int(o.at("seed"), o.path("seed")));
  } else if (s.kind == "voxel") {
    s.at = get_ivec3(o.at("at"), o.path("at"));
    for (int i = 0; i < 3; ++i) {
      if (s.at[i] < 0 || s.at[i] >= dims[i]) throw ConfigError(o.path("at"), "outside the volume");
    }
  } else if (s.kind == "corners") {
    const json& list = get_array(o.at("corners"), o.path("corners"));
    if (list.empty()) throw ConfigError(o.path("corners"), "empty list");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string p = fmt::format("{}/{}", o.path("corners"), i);
      const IVec3 b = get_ivec3(list[i], p);
      std::array<int, 3> c{};
      for (int a = 0; a < 3; ++a) {
        if (b[a] != 0 && b[a] != 1)
          throw ConfigError(p, "a corner is [bx, by, bz] with bits 0 or 1");
        c[a] = static_cast<int>(b[a]);
      }
      s.corners.push_back(c);
    }
  } else if (s.kind != "empty" && s.kind != "full") {
    throw ConfigError(o.path("kind"), "unknown volume kind '" + s.kind +
                                          "': expected empty, full, random, voxel or corners");
  }
  o.finish();
  return s;
}

// Each object of the list at o[key] (if given), read by `read` and then checked for keys it did not
// read.
template <class Read>
void for_each_item(Obj& o, const char* key, Read&& read) {
  if (!o.has(key)) return;
  const std::string p = o.path(key);
  const json& list = get_array(o.at(key), p);
  for (std::size_t i = 0; i < list.size(); ++i) {
    Obj item(list[i], fmt::format("{}/{}", p, i));
    read(item);
    item.finish();
  }
}

void read_minor(const json& v, const std::string& path, HardSetupLimit& lim, int i) {
  if (v.is_number_integer()) {
    lim.minor[i] = get_int(v, path);
    return;
  }
  const std::string s = get_string(v, path);
  int sign = 1;
  std::string rest;
  if (s.rfind("-w", 0) == 0) {
    sign = -1;
    rest = s.substr(2);
    if (!rest.empty() && rest[0] != '+') throw ConfigError(path, "expected -w or -w+K");
  } else if (s.rfind('w', 0) == 0) {
    rest = s.substr(1);
    if (!rest.empty() && rest[0] != '-') throw ConfigError(path, "expected w or w-K");
  } else {
    throw ConfigError(path, "a minor component is an integer, \"w-K\" or \"-w+K\"");
  }
  std::int64_t k = 0;
  if (!rest.empty()) {
    try {
      std::size_t used = 0;
      k = std::stoll(rest.substr(1), &used);
      if (used != rest.size() - 1 || k < 0) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw ConfigError(path, "expected w-K or -w+K with K a non-negative integer");
    }
  }
  lim.relative[i] = true;
  lim.relative_sign[i] = sign;
  lim.minor[i] = k;
}

HardCase read_case(const json& v, const std::string& path) {
  Obj o(v, path);
  HardCase c;
  c.name = get_string(o.at("name"), o.path("name"));
  if (c.name.empty() || !std::all_of(c.name.begin(), c.name.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
      })) {
    throw ConfigError(o.path("name"), "a case name is [A-Za-z0-9_]+");
  }
  c.proves = get_string(o.at("proves"), o.path("proves"));
  c.dims = get_ivec3(o.at("dims"), o.path("dims"));
  for (auto n : c.dims) {
    if (n <= 0 || n > (1 << 16)) throw ConfigError(o.path("dims"), "dims must be in [1, 65536]");
  }
  c.volume = read_volume(o.at("volume"), o.path("volume"), c.dims);
  if (o.has("directions")) {
    const std::string p = o.path("directions");
    const json& list = get_array(o.at("directions"), p);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string pi = fmt::format("{}/{}", p, i);
      if (list[i].is_array()) {
        const IVec3 d = get_ivec3(list[i], pi);
        if (d == IVec3{0, 0, 0}) throw ConfigError(pi, "zero direction");
        c.directions.push_back(d);
        continue;
      }
      Obj g(list[i], pi);
      const IVec3 m = get_ivec3(g.at("signed_permutations"), g.path("signed_permutations"));
      if (m == IVec3{0, 0, 0}) throw ConfigError(g.path("signed_permutations"), "zero magnitudes");
      for (const IVec3& d : signed_permutations(m)) c.directions.push_back(d);
      g.finish();
    }
  }
  if (o.has("mirror48")) {
    const IVec3 m = get_ivec3(o.at("mirror48"), o.path("mirror48"));
    if (m[0] <= 0 || m[1] < 0 || m[2] < 0 || m[1] > m[0] || m[2] > m[0]) {
      throw ConfigError(o.path("mirror48"),
                        "mirror48 magnitudes need m0 > 0 and m0 >= m1, m2 >= 0");
    }
    c.mirror48 = std::array<std::int64_t, 3>{m[0], m[1], m[2]};
  }
  for_each_item(o, "setup_limit", [&](Obj& s) {
    HardSetupLimit lim;
    const std::int64_t axis = get_int(s.at("major_axis"), s.path("major_axis"));
    if (axis < 0 || axis > 2) throw ConfigError(s.path("major_axis"), "major_axis is 0, 1 or 2");
    lim.major_axis = static_cast<int>(axis);
    const std::int64_t sign = get_int(s.at("sign"), s.path("sign"));
    if (sign != 1 && sign != -1) throw ConfigError(s.path("sign"), "sign is 1 or -1");
    lim.sign = static_cast<int>(sign);
    const json& minor = get_array(s.at("minor"), s.path("minor"), 2);
    for (int k = 0; k < 2; ++k)
      read_minor(minor[k], fmt::format("{}/{}", s.path("minor"), k), lim, k);
    c.setup_limits.push_back(lim);
  });
  for_each_item(o, "refused", [&](Obj& r) {
    HardRefusal ref;
    ref.direction = get_ivec3(r.at("direction"), r.path("direction"));
    ref.message = get_string(r.at("message"), r.path("message"));
    if (r.has("space")) {
      const std::string s = get_string(r.at("space"), r.path("space"));
      if (s == "rays")
        ref.space = IndexSpace::rays;
      else if (s == "pixels")
        ref.space = IndexSpace::pixels;
      else
        throw ConfigError(r.path("space"), "space is rays or pixels");
    }
    c.refusals.push_back(ref);
  });
  for_each_item(o, "rays", [&](Obj& r) {
    HardRay ray;
    ray.label = get_string(r.at("label"), r.path("label"));
    ray.origin = get_vec3(r.at("origin"), r.path("origin"));
    ray.direction = get_vec3(r.at("direction"), r.path("direction"));
    if (ray.direction == Vec3{0, 0, 0}) throw ConfigError(r.path("direction"), "zero direction");
    c.rays.push_back(ray);
  });
  if (o.has("far_origin")) c.far_origin = get_bool(o.at("far_origin"), o.path("far_origin"));
  if (o.has("screen")) {
    const std::int64_t s = get_int(o.at("screen"), o.path("screen"));
    if (s < 1 || s > 256) throw ConfigError(o.path("screen"), "screen must be in [1, 256]");
    c.screen = static_cast<int>(s);
  }
  if (c.directions.empty() && !c.mirror48 && c.setup_limits.empty() && c.refusals.empty() &&
      c.rays.empty()) {
    throw ConfigError(path, "a case needs directions, mirror48, setup_limit, refused or rays");
  }
  o.finish();
  return c;
}

// ---------------------------------------------------------------------------------------------
// Volumes and views.

std::shared_ptr<Volume> base_volume(const HardVolumeSpec& s, const Dims& dims) {
  if (s.kind == "random") return std::make_shared<Volume>(random_volume(dims, s.fill, s.seed));
  auto v = std::make_shared<Volume>(dims, DType::u8);
  if (s.kind == "full") {
    std::fill(v->data<std::uint8_t>(), v->data<std::uint8_t>() + v->voxel_count(), 255);
  } else if (s.kind == "voxel") {
    v->set(v->index(s.at), 255);
  }
  return v;
}

struct VolumeVariant {
  std::string label;
  std::shared_ptr<const Volume> volume;
};

std::vector<VolumeVariant> volume_variants(const HardCase& c) {
  if (c.volume.kind != "corners") return {{"", base_volume(c.volume, c.dims)}};
  std::vector<VolumeVariant> out;
  for (const auto& b : c.volume.corners) {
    auto v = std::make_shared<Volume>(c.dims, DType::u8);
    const IVec3 p{b[0] ? c.dims[0] - 1 : 0, b[1] ? c.dims[1] - 1 : 0, b[2] ? c.dims[2] - 1 : 0};
    v->set(v->index(p), 255);
    out.push_back({fmt::format("corner ({},{},{}) ", p[0], p[1], p[2]), v});
  }
  return out;
}

constexpr int kPlacements[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                   {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};

IVec3 limit_direction(const HardCase& c, const HardSetupLimit& lim, std::int64_t w) {
  IVec3 d{};
  d[lim.major_axis] = lim.sign * w;
  const int others[2] = {lim.major_axis == 0 ? 1 : 0, lim.major_axis == 2 ? 1 : 2};
  const std::int64_t w_max = setup_limit_w(c.dims, lim.major_axis);
  for (int k = 0; k < 2; ++k) {
    d[others[k]] = lim.relative[k] ? lim.relative_sign[k] * (w_max - lim.minor[k]) : lim.minor[k];
  }
  return d;
}

std::string dir_str(const IVec3& d) {
  return fmt::format("({},{},{})", d[0], d[1], d[2]);
}
std::string vec_str(const Vec3& v) {
  return fmt::format("({:a},{:a},{:a})", v[0], v[1], v[2]);  // hex floats: exact, replayable
}

// ---------------------------------------------------------------------------------------------
// Floating-point exceptions.

constexpr int kTrapped = FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW;
char g_breadcrumb[2048] = "nothing yet";
std::once_flag g_handler_once;

extern "C" void on_sigfpe(int sig) {
  static const char prefix[] = "\ndrc hard cases: floating-point trap (SIGFPE) in: ";
  [[maybe_unused]] ssize_t ignored = write(STDERR_FILENO, prefix, sizeof prefix - 1);
  ignored = write(STDERR_FILENO, g_breadcrumb, std::strlen(g_breadcrumb));
  ignored = write(STDERR_FILENO, "\n", 1);
  std::signal(sig, SIG_DFL);
  std::raise(sig);  // delivered when the handler returns (a hardware trap also re-executes)
}

std::string fp_names(int flags) {
  std::string s;
  if (flags & FE_INVALID) s += " FE_INVALID";
  if (flags & FE_DIVBYZERO) s += " FE_DIVBYZERO";
  if (flags & FE_OVERFLOW) s += " FE_OVERFLOW";
  return s.empty() ? " none" : s;
}

// Clears the flags, traps in trap mode; raised() tells which trapped exceptions happened since.
class FpScope {
 public:
  explicit FpScope(FpMode mode) : mode_(mode) {
    std::feclearexcept(FE_ALL_EXCEPT);
    if (mode_ == FpMode::trap) enable_fp_traps(true);
  }
  ~FpScope() {
    if (mode_ == FpMode::trap) enable_fp_traps(false);
  }
  FpScope(const FpScope&) = delete;
  FpScope& operator=(const FpScope&) = delete;
  int raised() const { return std::fetestexcept(kTrapped); }

 private:
  FpMode mode_;
};

// oneTBB workers keep their own FP environment: every thread entering the observed arena gets
// the traps, and loses them when it leaves.
class TrapObserver : public tbb::task_scheduler_observer {
 public:
  explicit TrapObserver(tbb::task_arena& arena) : tbb::task_scheduler_observer(arena) {
    observe(true);
  }
  ~TrapObserver() override { observe(false); }
  void on_scheduler_entry(bool) override {
    std::feclearexcept(FE_ALL_EXCEPT);
    feenableexcept(kTrapped);
  }
  void on_scheduler_exit(bool) override { fedisableexcept(kTrapped); }
};

// ---------------------------------------------------------------------------------------------
// Checks.

struct Recorder {
  KernelCaseResult& result;
  std::string context;
  template <class What>
  void check(Invariant i, bool ok, What&& what) {
    InvariantResult& r = result.at(i);
    r.applicable = true;
    ++r.checked;
    if (!ok && r.failed++ == 0) r.first_failure = context + ": " + what();
  }
};

bool finite3(const float* v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

std::string bad_ray_image(const RayImage& r) {
  for (std::size_t i = 0; i < r.depth.size(); ++i) {
    const auto k1 = r.k1_min + static_cast<std::int64_t>(i) / r.cols;
    const auto k2 = r.k2_min + static_cast<std::int64_t>(i) % r.cols;
    if (!std::isfinite(r.value[i])) return fmt::format("ray ({},{}) value {}", k1, k2, r.value[i]);
    if (r.depth[i] < -1 || r.hit_x[i] < -1 || (r.depth[i] < 0) != (r.hit_x[i] < 0)) {
      return fmt::format("ray ({},{}) depth {} hit_x {}", k1, k2, r.depth[i], r.hit_x[i]);
    }
  }
  return {};
}

std::string bad_screen(const ScreenImage& s) {
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      const std::size_t i = s.at(x, y);
      if (s.hit[i] > 1 || !std::isfinite(s.depth[i]) || !std::isfinite(s.value[i]) ||
          !std::isfinite(s.shade[i]) || !finite3(&s.normal[3 * i]) ||
          (!s.hit[i] && s.depth[i] != -1.0f)) {
        return fmt::format("pixel ({},{}): hit {} depth {} value {} shade {} normal ({},{},{})", x,
                           y, s.hit[i], s.depth[i], s.value[i], s.shade[i], s.normal[3 * i],
                           s.normal[3 * i + 1], s.normal[3 * i + 2]);
      }
    }
  }
  return {};
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}
bool same_screen(const ScreenImage& a, const ScreenImage& b) {
  return a.width == b.width && a.height == b.height && same_bits(a.hit, b.hit) &&
         same_bits(a.depth, b.depth) && same_bits(a.normal, b.normal) &&
         same_bits(a.value, b.value) && same_bits(a.shade, b.shade);
}
std::string counters_str(const Counters& c) {
  return fmt::format("rectangle {} crossing {} hit {} tested {} proven empty {}", c.rays_rectangle,
                     c.rays_crossing, c.rays_hit, c.voxels_tested, c.voxels_proven_empty);
}

// Mirrored views skip different voxels (bricks sit on the mirrored layout's grid): what must be
// invariant is tested + skipped, and the ray counters.
bool same_but_skipping(const Counters& a, const Counters& b) {
  return a.rays_rectangle == b.rays_rectangle && a.rays_crossing == b.rays_crossing &&
         a.rays_hit == b.rays_hit &&
         a.voxels_tested + a.voxels_proven_empty == b.voxels_tested + b.voxels_proven_empty;
}

// One frame: prepare, cast, image stages, each under the FP check.
Frame cast_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                 VisitCounts* visits, Recorder& rec, FpMode mode, bool check_fp,
                 const std::string& what) {
  Frame frame;
  KernelInput input = in;
  std::shared_ptr<const void> prepared;
  {
    FpScope fp(mode);
    set_fp_breadcrumb(rec.context + ", " + what + ": prepare + cast");
    prepared = prepare_kernel(kernel, in.volume, in.view, in.params);
    input.prepared = prepared.get();
    prepare_frame(kernel, in.view, in.screen, frame);
    FrameBuffers buffers{&frame.rays, &frame.screen, visits};
    cast(kernel, input, parallel, buffers, frame.counters);
    const int raised = fp.raised();
    if (check_fp) {
      rec.check(Invariant::fp, raised == 0,
                [&] { return what + ": the cast raised" + fp_names(raised); });
    }
  }
  {
    FpScope fp(mode);
    set_fp_breadcrumb(rec.context + ", " + what + ": image stages");
    finish_screen(kernel, input, frame);
    const int raised = fp.raised();
    if (check_fp) {
      rec.check(Invariant::fp, raised == 0,
                [&] { return what + ": the image stages raised" + fp_names(raised); });
    }
  }
  return frame;
}

Frame threads1(const KernelInfo& kernel, const KernelInput& in, VisitCounts* visits, Recorder& rec,
               FpMode mode, const std::string& what) {
  const ThreadLimit one(1);
  return cast_frame(kernel, in, ParallelOptions{}, visits, rec, mode, true, what);
}

Frame threads2(const KernelInfo& kernel, const KernelInput& in, std::int64_t grain, Recorder& rec,
               FpMode mode) {
  ParallelOptions parallel;
  parallel.grain = grain;
  parallel.partitioner = Partitioner::simple;
  Frame frame;
  // Flags mode cannot see the workers' flags: the run is held to bit-identity with threads 1.
  run_two_threads(mode, [&] {
    frame = cast_frame(kernel, in, parallel, nullptr, rec, mode, mode == FpMode::trap, "2 threads");
  });
  return frame;
}

struct ViewRun {
  const HardCaseConfig& config;
  const HardCase& hc;
  const KernelInfo& kernel;
  FpMode mode;
  KernelCaseResult& result;
};

// Replays one real ray through the kernel's trace hook; checks it; compares a 6-connected walk
// with the exact traversal of its own inputs and of the intended ray.
void trace_ray(ViewRun& run, Recorder& rec, const KernelInput& in, const Vec3& origin,
               const Vec3& direction, const RationalRay* intended,
               std::optional<TraversalFigures>& figures, const std::string& what) {
  const Dims& n = in.volume.dims();
  RayTrace tr;
  {
    FpScope fp(run.mode);
    set_fp_breadcrumb(rec.context + ", " + what);
    run.kernel.trace(in, origin, direction, tr);
    const int raised = fp.raised();
    rec.check(Invariant::fp, raised == 0,
              [&] { return what + ": the trace raised" + fp_names(raised); });
  }
  bool finite = std::isfinite(tr.depth) && std::isfinite(tr.t_enter) && std::isfinite(tr.t_exit);
  for (double t : tr.t) finite = finite && std::isfinite(t);
  if (!tr.crossed) finite = std::isfinite(tr.depth);
  rec.check(Invariant::finite, finite, [&] {
    return fmt::format("{}: non-finite trace (t_enter {} t_exit {} depth {})", what, tr.t_enter,
                       tr.t_exit, tr.depth);
  });
  bool inside = !tr.left_box;
  for (const IVec3& p : tr.voxels) {
    for (int a = 0; a < 3; ++a) inside = inside && p[a] >= 0 && p[a] < n[a];
  }
  rec.check(Invariant::bounds, inside, [&] { return what + ": a voxel outside the volume"; });
  // A monotone 6-connected path inside the box holds at most n0 + n1 + n2 - 2 voxels; other
  // traces are held to the bound the kernel states.
  const std::int64_t bound = tr.six_connected ? n[0] + n[1] + n[2] - 2 : tr.step_bound;
  rec.check(Invariant::steps,
            !tr.bound_reached && static_cast<std::int64_t>(tr.voxels.size()) <= bound, [&] {
              return fmt::format("{}: {} entries, bound {}{}", what, tr.voxels.size(), bound,
                                 tr.bound_reached ? " (the kernel's guard fired)" : "");
            });
  const std::string sound = check_trace(tr, n);
  rec.check(Invariant::replay, sound.empty(), [&] { return what + ": " + sound; });
  if (!tr.six_connected) return;
  run.result.traversal = true;
  if (!figures) figures.emplace();
  // Own inputs: what the kernel walked (its rounded origin and direction). Intended: the ray the
  // harness meant (null: the inputs as given, in double).
  // A direction the kernel's type rounds to zero (every component denormal in double, float)
  // is no line: the exact set of the own inputs is then empty.
  const bool zero = tr.direction == Vec3{0, 0, 0};
  const ExactTraversal own =
      zero ? ExactTraversal{} : exact_traversal(n, rational_ray(tr.origin, tr.direction));
  figures->own += compare_traversal(own, tr.voxels);
  if (intended == nullptr && tr.origin == origin && tr.direction == direction) {
    figures->intended += compare_traversal(own, tr.voxels);
  } else {
    const RationalRay meant = intended != nullptr ? *intended : rational_ray(origin, direction);
    figures->intended += compare_traversal(exact_traversal(n, meant), tr.voxels);
  }
}

std::string view_context(const KernelInfo& k, const HardCase& c, const HardView& v) {
  const Dims& n = v.volume->dims();
  return fmt::format("kernel {} case {} {} dims {}x{}x{}", k.name, c.name, v.label, n[0], n[1],
                     n[2]);
}

struct RayImages {
  std::array<RayImage, 2> image;  // [visit-all, first-hit]
  std::array<Counters, 2> counters;
};

std::optional<RayImages> run_ray_view(ViewRun& run, const HardView& hv, int screen_width) {
  const KernelInfo& kernel = run.kernel;
  const Volume& volume = *hv.volume;
  const View view(volume.dims(), hv.direction);
  const Screen screen = make_screen(view, screen_width);
  const std::uint64_t voxels = volume.voxel_count();
  RayImages out;
  for (int m = 0; m < 2; ++m) {
    const bool early = m == 1;
    RenderParams params;
    params.threshold = run.config.threshold;
    params.early_termination = early;
    const KernelInput in{volume, view, screen, params};
    Recorder rec{run.result,
                 view_context(kernel, run.hc, hv) + (early ? " first-hit" : " visit-all")};
    const Frame f1 = threads1(kernel, in, nullptr, rec, run.mode, "1 thread");
    const std::string bad_rays = bad_ray_image(f1.rays), bad_pixels = bad_screen(f1.screen);
    rec.check(Invariant::finite, bad_rays.empty() && bad_pixels.empty(),
              [&] { return bad_rays + bad_pixels; });

    VisitCounts visits(voxels);
    const Frame fv = threads1(kernel, in, &visits, rec, run.mode, "1 thread, verify path");
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < visits.size(); ++i) sum += visits[i];
    rec.check(Invariant::bounds, sum == fv.counters.voxels_tested + fv.counters.samples, [&] {
      return fmt::format("{} voxel tests and {} samples counted, {} landed on voxels",
                         fv.counters.voxels_tested, fv.counters.samples, sum);
    });
    const VisitReport report = verify_fr(volume, view, params, fv.rays, visits, kernel.name);
    // Stated bound: no voxel tested twice, so at most n0 n1 n2 tests (each ray at most X), and in
    // visit-all mode exactly n0 n1 n2.
    const bool all = !early || !kernel.honours_early_termination;
    rec.check(Invariant::steps,
              report.histogram[2] + report.histogram[3] == 0 &&
                  f1.counters.voxels_tested <= voxels &&
                  (!all || !kernel.exactly_once ||
                   f1.counters.voxels_tested + f1.counters.voxels_proven_empty ==
                       voxels),  // skipped: proven empty
              [&] {
                return fmt::format("{} tests for {} voxels, {} voxels tested twice or more",
                                   f1.counters.voxels_tested, voxels,
                                   report.histogram[2] + report.histogram[3]);
              });
    if (kernel.exactly_once) {
      rec.check(Invariant::exactly_once, report.ok(), [&] { return report.first_bad; });
    } else {
      rec.check(Invariant::exactly_once, report.image_exact, [&] { return report.first_bad; });
    }
    const std::string replay = compare_ray_images(f1.rays, fv.rays, "timed vs verify path");
    rec.check(Invariant::replay, replay.empty() && f1.counters == fv.counters, [&] {
      return replay.empty()
                 ? "counters " + counters_str(f1.counters) + " vs " + counters_str(fv.counters)
                 : replay;
    });
    if (!kernel.reference
             .empty()) {  // fr_ray and fr_slice against full_scan, full_scan against fr_ray
      const KernelInfo& reference = reference_kernel(kernel);
      const Frame ff = threads1(reference, in, nullptr, rec, run.mode, reference.name);
      const std::string diff = compare_ray_images(ff.rays, f1.rays, "vs " + reference.name);
      const Counters& a = f1.counters;
      const Counters& b = ff.counters;
      rec.check(Invariant::full_scan,
                diff.empty() && a.rays_rectangle == b.rays_rectangle &&
                    a.rays_crossing == b.rays_crossing && a.rays_hit == b.rays_hit,
                [&] {
                  return diff.empty()
                             ? counters_str(a) + " vs " + reference.name + " " + counters_str(b)
                             : diff;
                });
    }
    const Frame f2 = threads2(kernel, in, run.config.grain, rec, run.mode);
    const std::string tdiff = compare_ray_images(f1.rays, f2.rays, "threads 1 vs 2");
    rec.check(Invariant::threads,
              tdiff.empty() && f1.counters == f2.counters && same_screen(f1.screen, f2.screen),
              [&] {
                return tdiff.empty() ? "counters " + counters_str(f1.counters) + " vs " +
                                           counters_str(f2.counters) + " or the screen differ"
                                     : tdiff;
              });
    out.image[m] = f1.rays;
    out.counters[m] = f1.counters;
  }
  return out;
}

void run_pixel_view(ViewRun& run, const HardView& hv, int screen_width) {
  const KernelInfo& kernel = run.kernel;
  const Volume& volume = *hv.volume;
  const View view(volume.dims(), hv.direction);
  const Screen screen = make_screen(view, screen_width);
  for (int m = 0; m < 2; ++m) {
    const bool early = m == 1;
    RenderParams params;
    params.threshold = run.config.threshold;
    params.early_termination = early;
    const KernelInput in{volume, view, screen, params};
    Recorder rec{run.result,
                 view_context(kernel, run.hc, hv) + (early ? " first-hit" : " visit-all")};
    const Frame f1 = threads1(kernel, in, nullptr, rec, run.mode, "1 thread");
    std::string bad = bad_screen(f1.screen);
    rec.check(Invariant::finite, bad.empty(), [&] { return bad; });
    {
      FpScope fp(run.mode);
      set_fp_breadcrumb(rec.context + ", verify_pixels replay");
      const PixelReport report = verify_pixels(kernel, in, f1.screen);
      const int raised = fp.raised();
      rec.check(Invariant::fp, raised == 0, [&] { return "the replay raised" + fp_names(raised); });
      rec.check(Invariant::replay, report.ok(), [&] { return report.first_bad; });
    }
    const Frame f2 = threads2(kernel, in, run.config.grain, rec, run.mode);
    rec.check(Invariant::threads, f1.counters == f2.counters && same_screen(f1.screen, f2.screen),
              [&] {
                return "counters " + counters_str(f1.counters) + " vs " +
                       counters_str(f2.counters) + " or the screen images differ";
              });
    if (early || kernel.trace == nullptr) continue;
    // Every pixel's ray, walked to its exit, against the exact traversal; then from far behind.
    const Vec3 u = view.unit_direction();
    const double far = run.config.far_origin_distance;
    for (int y = 0; y < screen.height; ++y) {
      for (int x = 0; x < screen.width; ++x) {
        const Vec3 o = screen.pixel_center(x, y);
        trace_ray(run, rec, in, o, u, nullptr, run.result.near,
                  fmt::format("pixel ({},{}) ray o {} u {}", x, y, vec_str(o), vec_str(u)));
        if (!run.hc.far_origin) continue;
        const Vec3 of{o[0] - far * u[0], o[1] - far * u[1], o[2] - far * u[2]};
        const RationalRay intended = rational_ray(o, u);
        trace_ray(run, rec, in, of, u, &intended, run.result.far,
                  fmt::format("pixel ({},{}) far ray o {} u {}", x, y, vec_str(of), vec_str(u)));
      }
    }
  }
}

// The mirror invariant: see the comment above run_hard_case.
void check_mirror(ViewRun& run, const std::vector<HardView>& views,
                  const std::vector<std::optional<RayImages>>& images) {
  const HardCase& c = run.hc;
  const auto& m = *c.mirror48;
  std::size_t canon_index = views.size();
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (views[i].mirror_placement == 0 && views[i].mirror_signs == 0) canon_index = i;
  }
  if (canon_index == views.size() || !images[canon_index]) return;
  const View canon(c.dims, {m[0], m[1], m[2]});
  const RayImages& ci = *images[canon_index];
  for (std::size_t vi = 0; vi < views.size(); ++vi) {
    const HardView& hv = views[vi];
    if (hv.mirror_placement < 0 || !images[vi]) continue;
    const int* sigma = kPlacements[hv.mirror_placement];
    const View view(hv.volume->dims(), hv.direction);
    Recorder rec{run.result, view_context(run.kernel, c, hv)};
    // The tie rule keeps the content's major axis major unless a tied magnitude sits on a lower
    // original axis.
    bool major_kept = true;
    for (int r = 1; r < 3; ++r) major_kept = major_kept && !(m[r] == m[0] && sigma[r] < sigma[0]);
    rec.check(Invariant::mirror, (view.major() == sigma[0]) == major_kept, [&] {
      return fmt::format("major axis {} but the tie rule predicts {}", view.major(),
                         major_kept ? "the content's" : "another");
    });
    if (!major_kept) continue;  // the rays are other digital lines: no ray-to-ray map
    // View minor slot j holds content role r_j; that k is reversed when its magnitude is 0 and
    // its axis was flipped (a zero component keeps sign +, so normalization cannot undo it).
    int role[3] = {0, 0, 0};
    bool reversed[3] = {false, false, false};
    for (int j = 1; j < 3; ++j) {
      for (int r = 1; r < 3; ++r) {
        if (sigma[r] == view.axes()[j]) role[j] = r;
      }
      reversed[j] = m[role[j]] == 0 && ((hv.mirror_signs >> sigma[role[j]]) & 1);
    }
    const std::int64_t kmin[3] = {0, canon.k1_min(), canon.k2_min()};
    const std::int64_t kmax[3] = {0, canon.k1_max(), canon.k2_max()};
    const RayImages& got = *images[vi];
    for (int mode = 0; mode < 2; ++mode) {
      const RayImage& a = got.image[mode];
      const RayImage& b = ci.image[mode];
      std::string bad;
      const std::int64_t count[3] = {0, canon.k1_count(), canon.k2_count()};
      const bool sizes = view.a1() == m[role[1]] && view.a2() == m[role[2]] &&
                         a.rows == count[role[1]] && a.cols == count[role[2]];
      for (std::int64_t k1 = view.k1_min(); sizes && k1 <= view.k1_max() && bad.empty(); ++k1) {
        for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max() && bad.empty(); ++k2) {
          std::int64_t ck[3] = {0, 0, 0};
          const std::int64_t kv[3] = {0, k1, k2};
          for (int j = 1; j < 3; ++j) {
            const int r = role[j];
            ck[r] = reversed[j] ? kmin[r] + kmax[r] - kv[j] : kv[j];
          }
          if (ck[1] < kmin[1] || ck[1] > kmax[1] || ck[2] < kmin[2] || ck[2] > kmax[2]) {
            bad = fmt::format("ray ({},{}) maps to ({},{}), outside the canonical rectangle", k1,
                              k2, ck[1], ck[2]);
            break;
          }
          const std::size_t i = a.at(k1, k2), j = b.at(ck[1], ck[2]);
          if (a.depth[i] != b.depth[j] || a.hit_x[i] != b.hit_x[j] ||
              std::bit_cast<std::uint32_t>(a.value[i]) !=
                  std::bit_cast<std::uint32_t>(b.value[j])) {
            bad = fmt::format(
                "ray ({},{}) depth {} hit_x {} value {}, canonical ray ({},{}) depth "
                "{} hit_x {} value {}",
                k1, k2, a.depth[i], a.hit_x[i], a.value[i], ck[1], ck[2], b.depth[j], b.hit_x[j],
                b.value[j]);
          }
        }
      }
      rec.check(
          Invariant::mirror,
          sizes && bad.empty() && same_but_skipping(got.counters[mode], ci.counters[mode]), [&] {
            if (!sizes) {
              return fmt::format(
                  "w, a1, a2 = {}, {}, {} for canonical magnitudes ({},{},{}) and "
                  "rectangle {}x{} vs {}x{}",
                  view.w(), view.a1(), view.a2(), m[0], m[1], m[2], a.rows, a.cols, b.rows, b.cols);
            }
            return (mode ? "first-hit: " : "visit-all: ") +
                   (bad.empty() ? "counters " + counters_str(got.counters[mode]) +
                                      " vs canonical " + counters_str(ci.counters[mode])
                                : bad);
          });
    }
  }
}

void check_refusals(ViewRun& run, int screen_width) {
  for (const HardRefusal& rf : run.hc.refusals) {
    const bool expected = !rf.space || *rf.space == run.kernel.space;
    Recorder rec{run.result, fmt::format("kernel {} case {} dir {} dims {}x{}x{}", run.kernel.name,
                                         run.hc.name, dir_str(rf.direction), run.hc.dims[0],
                                         run.hc.dims[1], run.hc.dims[2])};
    std::string message;
    bool refused = false;
    try {
      const View view(run.hc.dims, rf.direction);
      const Screen screen = make_screen(view, screen_width);
      Frame frame;
      prepare_frame(run.kernel, view, screen, frame);
    } catch (const std::invalid_argument& e) {
      refused = true;
      message = e.what();
    }
    if (expected) {
      rec.check(Invariant::refusal, refused && message.find(rf.message) != std::string::npos, [&] {
        return refused ? "refused with '" + message + "', expected '" + rf.message + "'"
                       : "accepted, expected a refusal with '" + rf.message + "'";
      });
    } else {
      rec.check(Invariant::refusal, !refused,
                [&] { return "refused with '" + message + "', expected it to run"; });
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

HardCaseConfig parse_hard_cases(const json& j) {
  Obj o(j, "");
  HardCaseConfig c;
  c.description = get_string(o.at("description"), "/description");
  const std::int64_t screen = get_int(o.at("screen"), "/screen");
  if (screen < 1 || screen > 256) throw ConfigError("/screen", "screen must be in [1, 256]");
  c.screen = static_cast<int>(screen);
  c.threshold = get_number(o.at("threshold"), "/threshold");
  c.grain = get_int(o.at("grain"), "/grain");
  if (c.grain < 1) throw ConfigError("/grain", "grain must be >= 1");
  c.far_origin_distance = get_number(o.at("far_origin_distance"), "/far_origin_distance");
  if (!(c.far_origin_distance > 0)) throw ConfigError("/far_origin_distance", "must be positive");
  const json& cases = get_array(o.at("cases"), "/cases");
  std::set<std::string> names;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string p = fmt::format("/cases/{}", i);
    HardCase hc = read_case(cases[i], p);
    if (!names.insert(hc.name).second)
      throw ConfigError(p + "/name", "duplicate case name " + hc.name);
    if (hc.screen == 0) hc.screen = c.screen;
    c.cases.push_back(std::move(hc));
  }
  if (c.cases.empty()) throw ConfigError("/cases", "no cases");
  o.finish();
  return c;
}

HardCaseConfig load_hard_cases(const std::string& path) {
  const json j = read_json_file(path);  // strict: no FIFO, no duplicate keys
  try {
    return parse_hard_cases(j);
  } catch (const ConfigError& e) {
    throw ConfigError(e.path(),
                      std::string(e.what()).substr(e.path().size() + 2) + " (in " + path + ")");
  }
}

std::int64_t setup_limit_w(const Dims& dims, int major_axis) {
  const std::int64_t X = dims[major_axis];
  const std::int64_t Y = dims[major_axis == 0 ? 1 : 0], Z = dims[major_axis == 2 ? 1 : 2];
  return (kMaxSetupMagnitude - 1) / (X + 2 * Y + 2 * Z + 4);
}

std::vector<HardView> expand_views(const HardCase& c) {
  std::vector<HardView> views;
  const std::vector<VolumeVariant> variants = volume_variants(c);
  for (const VolumeVariant& v : variants) {
    for (const IVec3& d : c.directions) {
      views.push_back({v.label + "dir " + dir_str(d), v.volume, d, std::nullopt});
    }
    for (const HardSetupLimit& lim : c.setup_limits) {
      const IVec3 d = limit_direction(c, lim, setup_limit_w(c.dims, lim.major_axis));
      views.push_back(
          {v.label + "set-up limit w_max, dir " + dir_str(d), v.volume, d, std::nullopt});
    }
    for (const HardRefusal& rf : c.refusals) {
      if (!rf.space) continue;
      const IndexSpace other =
          *rf.space == IndexSpace::rays ? IndexSpace::pixels : IndexSpace::rays;
      views.push_back({v.label + "dir " + dir_str(rf.direction) + " (refused by the other space)",
                       v.volume, rf.direction, other});
    }
  }
  if (c.mirror48) {
    // Canonical content N (normalized dims = c.dims, direction m >= 0) placed by sigma
    // (content axis r on original axis sigma[r]) and flipped per original axis by the sign bits;
    // the direction gets the same signed permutation.
    const Volume& N = *variants.front().volume;
    const auto& m = *c.mirror48;
    for (int pl = 0; pl < 6; ++pl) {
      for (int signs = 0; signs < 8; ++signs) {
        const int* sigma = kPlacements[pl];
        Dims dims{};
        IVec3 d{};
        for (int r = 0; r < 3; ++r) {
          dims[sigma[r]] = c.dims[r];
          d[sigma[r]] = ((signs >> sigma[r]) & 1) ? -m[r] : m[r];
        }
        auto v = std::make_shared<Volume>(dims, N.dtype());
        for (std::int64_t p2 = 0; p2 < dims[2]; ++p2) {
          for (std::int64_t p1 = 0; p1 < dims[1]; ++p1) {
            for (std::int64_t p0 = 0; p0 < dims[0]; ++p0) {
              const IVec3 p{p0, p1, p2};
              IVec3 q{};
              for (int r = 0; r < 3; ++r) {
                const int a = sigma[r];
                q[r] = ((signs >> a) & 1) ? dims[a] - 1 - p[a] : p[a];
              }
              v->set(v->index(p), N.value(N.index(q)));
            }
          }
        }
        views.push_back({fmt::format("mirror48 placement ({},{},{}) flips {} dir {}", sigma[0],
                                     sigma[1], sigma[2], signs, dir_str(d)),
                         v, d, std::nullopt, pl, signs});
      }
    }
  }
  return views;
}

const char* invariant_name(Invariant i) {
  static constexpr const char* kNames[] = {"finite", "bounds", "steps",        "threads",
                                           "fp",     "replay", "exactly-once", "= full_scan",
                                           "mirror", "refusal"};
  return kNames[static_cast<int>(i)];
}

const char* invariant_meaning(Invariant i) {
  switch (i) {
    case Invariant::finite:
      return "no NaN or Inf anywhere in the RayImage, the ScreenImage (depth, value, normal, "
             "shade) or a trace; a miss has depth -1";
    case Invariant::bounds:
      return "every visit lands on a voxel of the volume: FR visit counts sum to visits.tested, "
             "traces never leave the index range (the ASan+UBSan build also checks every read)";
    case Invariant::steps:
      return "stated bounds: FR kernels test no voxel twice (<= n0 n1 n2 tests, = in visit-all "
             "mode); a 6-connected trace has <= n0 + n1 + n2 - 2 voxels; other traces stay within "
             "the bound the kernel states and never hit their guard";
    case Invariant::threads:
      return "threads 1 (default grain) and threads 2 (grain from the config, simple "
             "partitioner) give bit-identical ray images, screen images and counters";
    case Invariant::fp:
      return "prepare + cast, the image stages and every trace raise none of FE_INVALID, "
             "FE_DIVBYZERO, FE_OVERFLOW";
    case Invariant::replay:
      return "pixel kernels: verify_pixels (every pixel replayed bit for bit, sound walk) and "
             "check_trace on every traced ray; ray kernels: the timed path equals the --verify "
             "path";
    case Invariant::exactly_once:
      return "verify_fr in both modes: the ray image equals the independent reference, "
             "visit-all tests every voxel exactly once, first-hit exactly the voxels in front of "
             "and including each hit";
    case Invariant::full_scan:
      return "the ray image (depth, hit_x, value) and the rectangle/crossing/hit counters equal "
             "full_scan's bit for bit (full_scan itself: n/a)";
    case Invariant::mirror:
      return "mirror48: the view keeps the content's major axis exactly when the tie rule says "
             "so, and then every ray's entry equals the canonical entry under the ray map, "
             "counters equal";
    case Invariant::refusal:
      return "directions that must be refused are, with the stated message; the same direction "
             "runs in the index space that need not refuse it";
  }
  return "";
}

bool KernelCaseResult::ok() const {
  return std::all_of(invariants.begin(), invariants.end(),
                     [](const InvariantResult& r) { return r.failed == 0; });
}

// The mirror invariant checked for ray-space kernels. For placement sigma (content axis r on
// original axis sigma[r]) and flips F (original axes whose content is reversed), the case has
// dims[sigma[r]] = n_r, d[sigma[r]] = -+m_r and V(p) = N(q), q_r = p[sigma r] or its reversal.
// If the view's major axis is sigma[0] (always when m0 is a strict maximum; with a tie exactly
// when sigma[0] is the lowest of the tied original axes), then its normalization undoes the flip
// of every axis with a negative component, its minor slots j = 1, 2 hold the content roles r_j
// in increasing original-axis order, and w, a1, a2 are m0, m[r_1], m[r_2]. The FR rays, spans and
// depths are functions of normalized coordinates only, so the view's ray (k1', k2') is the
// canonical ray with k_{r_j} = k'_j, except where m[r_j] = 0 and that axis was flipped: a zero
// component has sign +, the flip stays, F = 0 and k = -y, so k_{r_j} = kmin + kmax - k'_j.
// Depth (a = 0 there), hit_x and value are then equal bit for bit, and so are the counters.
// If a tie moves the major axis to another content axis, the rays are other digital lines and
// no ray-to-ray map exists: such views are held to everything else (exactly-once, = full_scan).
KernelCaseResult run_hard_case(const HardCaseConfig& config, const HardCase& c,
                               const KernelInfo& kernel, FpMode mode) {
  KernelCaseResult result;
  result.kernel = kernel.name;
  result.case_name = c.name;
  ViewRun run{config, c, kernel, mode, result};
  for (const std::int64_t n : c.dims) {  // outside the kernel's stated limits: does not apply
    if (n < kernel.min_dim || (kernel.max_dim > 0 && n > kernel.max_dim)) return result;
  }
  const std::vector<HardView> views = expand_views(c);
  std::vector<std::optional<RayImages>> images(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    const HardView& hv = views[i];
    if (hv.only_space && *hv.only_space != kernel.space) continue;
    ++result.views;
    try {
      if (kernel.space == IndexSpace::rays) {
        images[i] = run_ray_view(run, hv, c.screen);
      } else {
        run_pixel_view(run, hv, c.screen);
      }
    } catch (const std::invalid_argument& e) {  // refused although it must run
      Recorder rec{result, view_context(kernel, c, hv)};
      rec.check(Invariant::refusal, false, [&] { return std::string("refused: ") + e.what(); });
    }
  }
  if (c.mirror48 && kernel.space == IndexSpace::rays) check_mirror(run, views, images);
  // Set-up limits: w_max + 1 is refused for every kernel (the View refuses it).
  for (const HardSetupLimit& lim : c.setup_limits) {
    const std::int64_t w = setup_limit_w(c.dims, lim.major_axis);
    const IVec3 accepted = limit_direction(c, lim, w);
    const IVec3 refused = limit_direction(c, lim, w + 1);
    Recorder rec{result, fmt::format("kernel {} case {} dims {}x{}x{} set-up limit w_max = {}",
                                     kernel.name, c.name, c.dims[0], c.dims[1], c.dims[2], w)};
    const int M = lim.major_axis;
    const Dims& n = c.dims;
    const std::int64_t S = n[M] + 2 * n[M == 0 ? 1 : 0] + 2 * n[M == 2 ? 1 : 2] + 4;
    const bool tight =
        static_cast<__int128>(w) * S < static_cast<__int128>(kMaxSetupMagnitude) &&
        static_cast<__int128>(w + 1) * S >= static_cast<__int128>(kMaxSetupMagnitude);
    bool accepted_ok = false;
    std::string why;
    try {
      accepted_ok = View(n, accepted).major() == M;
      if (!accepted_ok) why = "the accepted direction has another major axis";
    } catch (const std::invalid_argument& e) {
      why = e.what();
    }
    rec.check(Invariant::refusal, tight && accepted_ok, [&] {
      return fmt::format(
          "w_max = {} with X + 2Y + 2Z + 4 = {}: {}", w, S,
          tight ? "dir " + dir_str(accepted) + " not accepted: " + why : "not tight");
    });
    std::string message;
    try {
      const View v(n, refused);
    } catch (const std::invalid_argument& e) {
      message = e.what();
    }
    rec.check(Invariant::refusal,
              message.find("overflows the 64-bit FR set-up") != std::string::npos, [&] {
                return "dir " + dir_str(refused) +
                       (message.empty() ? " was accepted" : " refused with '" + message + "'");
              });
  }
  check_refusals(run, c.screen);
  if (kernel.trace != nullptr && !c.rays.empty()) {
    // Explicit rays, walked to the exit on the case's volume, in the kernel's own scalar type.
    const std::vector<VolumeVariant> variants = volume_variants(c);
    const View view(c.dims, {1, 0, 0});
    const Screen screen = make_screen(view, 1);
    RenderParams params;
    params.threshold = config.threshold;
    params.early_termination = false;
    const KernelInput in{*variants.front().volume, view, screen, params};
    for (const HardRay& ray : c.rays) {
      Recorder rec{result, fmt::format("kernel {} case {} ray '{}' dims {}x{}x{}", kernel.name,
                                       c.name, ray.label, c.dims[0], c.dims[1], c.dims[2])};
      trace_ray(run, rec, in, ray.origin, ray.direction, nullptr, result.explicit_rays,
                fmt::format("o {} u {}", vec_str(ray.origin), vec_str(ray.direction)));
      if (!c.far_origin) continue;
      // Back along the unit direction (scaled by the largest component first: a denormal
      // direction has no representable length).
      const Vec3& u = ray.direction;
      const double m = std::max({std::fabs(u[0]), std::fabs(u[1]), std::fabs(u[2])});
      const Vec3 v{u[0] / m, u[1] / m, u[2] / m};
      const double s =
          config.far_origin_distance / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      const Vec3 of{ray.origin[0] - s * v[0], ray.origin[1] - s * v[1], ray.origin[2] - s * v[2]};
      const RationalRay intended = rational_ray(ray.origin, ray.direction);
      trace_ray(run, rec, in, of, u, &intended, result.explicit_far,
                fmt::format("far o {} u {}", vec_str(of), vec_str(u)));
    }
  }
  return result;
}

// ---------------------------------------------------------------------------------------------
// Markdown.

namespace {

std::string cell(const InvariantResult& r) {
  if (!r.applicable) return "—";
  if (r.failed == 0) return fmt::format("pass {}", r.checked);
  return fmt::format("**FAIL {}/{}**", r.failed, r.checked);
}

std::string figure(const TraversalMismatch& m) {
  return fmt::format("{} / {} ({}, {})", m.missed, m.extra, m.missed_interior, m.extra_untouched);
}

std::string escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|')
      out += "\\|";
    else if (ch == '\n')
      out += ' ';
    else
      out += ch;
  }
  return out;
}

}  // namespace

std::string hard_cases_markdown(const HardCaseConfig& config,
                                const std::vector<KernelCaseResult>& results,
                                const std::string& command) {
  std::string md;
  md += "# Hard cases: every kernel on every case\n\n";
  md += fmt::format(
      "Regenerate with `{}` (the same runner as the ctest suite "
      "`tests/hard_cases_test.cpp`, harness/verify/hard_cases.cpp). {}\n\n",
      command, config.description);
  md += fmt::format(
      "Harness built with: `{}`; __FAST_MATH__ {}. Here floating-point exceptions "
      "are tested by their flags after each single-thread kernel call; the ctest "
      "suite traps them (feenableexcept FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW), "
      "also in the oneTBB workers of the 2-thread run.\n\n",
      harness_compile_flags(), harness_built_with_fast_math() ? "defined" : "not defined");
  std::set<std::string> kernels;
  bool all_ok = true;
  for (const auto& r : results) {
    kernels.insert(r.kernel);
    all_ok = all_ok && r.ok();
  }
  md += fmt::format(
      "**Verdict: {}** ({} case x kernel runs, {} kernels).\n\n",
      all_ok ? "every invariant holds for every kernel on every case" : "FAILURES (see below)",
      results.size(), kernels.size());
  md += "## Invariants\n\n";
  for (int i = 0; i < kInvariantCount; ++i) {
    const auto inv = static_cast<Invariant>(i);
    md += fmt::format("- **{}**: {}\n", invariant_name(inv), invariant_meaning(inv));
  }
  md += "\nA cell is `pass N` (N checks, all passed), `FAIL f/N`, or — (does not apply).\n\n";
  md += "| case | kernel | views |";
  for (int i = 0; i < kInvariantCount; ++i)
    md += fmt::format(" {} |", invariant_name(static_cast<Invariant>(i)));
  md += "\n|---|---|---:|";
  for (int i = 0; i < kInvariantCount; ++i) md += "---|";
  md += "\n";
  for (const auto& r : results) {
    md += fmt::format("| {} | {} | {} |", r.case_name, r.kernel, r.views);
    for (const auto& inv : r.invariants) md += fmt::format(" {} |", cell(inv));
    md += "\n";
  }
  std::string failures;
  for (const auto& r : results) {
    for (int i = 0; i < kInvariantCount; ++i) {
      const auto& inv = r.invariants[static_cast<std::size_t>(i)];
      if (inv.failed) {
        failures +=
            fmt::format("- {} / {} / {}: {}\n", r.case_name, r.kernel,
                        invariant_name(static_cast<Invariant>(i)), escape(inv.first_failure));
      }
    }
  }
  if (!failures.empty()) md += "\n### First failure of each failing cell\n\n" + failures;

  md += "\n## The float DDA against the exact reference\n\n";
  md +=
      "Reference: harness/exact_traversal (GMP rationals), the voxels the real ray meets with "
      "positive length. Each cell is `missed / extra (missed interior, extra untouched)`: "
      "missed = reference voxels the walk did not visit, extra = visited voxels outside the "
      "reference; in parentheses the part no 6-connected walk is forced into (a skipped voxel "
      "the ray crosses inside, a visited voxel the ray never meets). The rest is geometry: at "
      "an exact edge or corner crossing a 6-connected walk passes through a voxel the ray only "
      "touches in a point (extra), and a ray lying in a face has voxels of positive length on "
      "both sides, the walk takes one (missed). *own* compares with the exact line of the "
      "kernel's own inputs (rounded to its scalar type): the error of the traversal "
      "arithmetic. *intended* compares with the harness's double ray (for far origins, the ray "
      "as it was before its origin was moved back): input rounding included.\n\n";
  md += fmt::format(
      "Ray sets: *near* = every pixel ray of every view (origin on the screen, "
      "the near plane of the bounding sphere), walked to its exit; *far* = the "
      "same rays started {:g} voxels further back; *explicit* = the case's listed "
      "rays; *explicit far* = those from {:g} voxels back.\n\n",
      config.far_origin_distance, config.far_origin_distance);
  std::vector<std::string> traversal;
  for (const auto& k : kernels) {
    for (const auto& r : results) {
      if (r.kernel == k && r.traversal) {
        traversal.push_back(k);
        break;
      }
    }
  }
  md += "| case | rays | count |";
  for (const auto& k : traversal) md += fmt::format(" {} own | {} intended |", k, k);
  md += "\n|---|---|---:|";
  for (std::size_t i = 0; i < traversal.size(); ++i) md += "---|---|";
  md += "\n";
  std::map<std::string, std::array<TraversalFigures, 4>> totals;
  std::map<std::string, std::array<bool, 4>> has_total;
  for (const auto& hc : config.cases) {
    for (int set = 0; set < 4; ++set) {
      static constexpr const char* kSets[] = {"near", "far", "explicit", "explicit far"};
      std::string row;
      std::uint64_t count = 0;
      bool any = false;
      for (const auto& k : traversal) {
        for (const auto& r : results) {
          if (r.kernel != k || r.case_name != hc.name) continue;
          const std::optional<TraversalFigures>* f[] = {&r.near, &r.far, &r.explicit_rays,
                                                        &r.explicit_far};
          if (!*f[set]) {
            row += " — | — |";
            continue;
          }
          any = true;
          const TraversalFigures& t = **f[set];
          count = t.own.rays;
          row += fmt::format(" {} | {} |", figure(t.own), figure(t.intended));
          auto& total = totals[k][static_cast<std::size_t>(set)];
          total.own += t.own;
          total.intended += t.intended;
          has_total[k][static_cast<std::size_t>(set)] = true;
        }
      }
      if (any) md += fmt::format("| {} | {} | {} |{}\n", hc.name, kSets[set], count, row);
    }
  }
  md +=
      "\nTotals over all cases; *wrong rays* = rays with a difference not forced by geometry (a "
      "skipped interior voxel or an untouched voxel visited), *differing* = any difference:\n\n";
  md +=
      "| kernel | rays | count | own | own wrong rays | own differing | intended | intended wrong "
      "rays | intended differing |\n";
  md += "|---|---|---:|---|---:|---:|---|---:|---:|\n";
  for (const auto& k : traversal) {
    for (int set = 0; set < 4; ++set) {
      static constexpr const char* kSets[] = {"near", "far", "explicit", "explicit far"};
      if (!has_total[k][static_cast<std::size_t>(set)]) continue;
      const TraversalFigures& t = totals[k][static_cast<std::size_t>(set)];
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", k, kSets[set],
                        t.own.rays, figure(t.own), t.own.rays_wrong, t.own.rays_differing,
                        figure(t.intended), t.intended.rays_wrong, t.intended.rays_differing);
    }
  }
  md += "\n## Cases\n\n| case | dims | views | proves |\n|---|---|---:|---|\n";
  for (const auto& hc : config.cases) {
    md += fmt::format("| {} | {}x{}x{} | {} | {} |\n", hc.name, hc.dims[0], hc.dims[1], hc.dims[2],
                      expand_views(hc).size(), escape(hc.proves));
  }
  return md;
}

int trapped_fp_exceptions() {
  return kTrapped;
}

void run_two_threads(FpMode mode, const std::function<void()>& body) {
  const ThreadLimit two(2);
  std::optional<FpScope> fp;
  if (mode == FpMode::trap) fp.emplace(mode);  // before the arena: its threads start trapped
  tbb::task_arena arena(2);
  std::optional<TrapObserver> observer;
  if (mode == FpMode::trap) observer.emplace(arena);
  arena.execute(body);
}

void enable_fp_traps(bool on) {
  std::call_once(g_handler_once, [] {
    struct sigaction sa {};
    sa.sa_handler = on_sigfpe;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(SIGFPE, &sa, nullptr);
  });
  if (on) {
    std::feclearexcept(FE_ALL_EXCEPT);
    feenableexcept(kTrapped);
  } else {
    fedisableexcept(kTrapped);
  }
}

void set_fp_breadcrumb(const std::string& what) {
  const std::size_t n = std::min(what.size(), sizeof g_breadcrumb - 1);
  std::memcpy(g_breadcrumb, what.data(), n);
  g_breadcrumb[n] = '\0';
}

bool harness_built_with_fast_math() {
#ifdef __FAST_MATH__
  return true;
#else
  return false;
#endif
}

const char* harness_compile_flags() {
#ifdef DRC_CXX_FLAGS
  return DRC_CXX_FLAGS;
#else
  return "(unknown)";
#endif
}

}  // namespace drc
