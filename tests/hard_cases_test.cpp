// The hard cases (configs/hard_cases.json). Every registered kernel (kernel_table(), so a kernel
// added later is covered without touching this file) runs every case of configs/hard_cases.json
// (read at run time from DRC_SOURCE_DIR, so config and suite cannot drift) through
// harness/hard_cases with floating-point exceptions trapped: in the calling thread for the
// single-thread runs, and in the oneTBB workers of the 2-thread run through an observer on its
// task_arena (tested below). The same runner writes results/hard_cases.md (`drc hardcases`). Also
// here: the exact reference (harness/exact_traversal) against an independent brute force, the
// config's strictness and coverage of the issue's list, the trap machinery itself (death tests),
// the absence of -ffast-math, and mutant kernels showing that the invariants can fail.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <sys/wait.h>

#include <atomic>
#include <cfenv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <thread>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "harness/core/screen.hpp"
#include "harness/experiment/config.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/exact_traversal.hpp"
#include "harness/verify/hard_cases.hpp"
#include "harness/verify/pixel_verify.hpp"

namespace drc {
namespace {

const std::string kConfigPath = std::string(DRC_SOURCE_DIR) + "/configs/hard_cases.json";

const HardCaseConfig& config() {
  static const HardCaseConfig c = load_hard_cases(kConfigPath);
  return c;
}

nlohmann::json config_json() {
  std::ifstream in(kConfigPath);
  return nlohmann::json::parse(in);
}

const HardCase& find_case(const std::string& name) {
  for (const HardCase& c : config().cases) {
    if (c.name == name) return c;
  }
  throw std::invalid_argument("no case " + name);
}

std::vector<std::string> kernel_names() {
  std::vector<std::string> names;
  for (const KernelInfo& k : kernel_table()) names.push_back(k.name);
  return names;
}

// ---------------------------------------------------------------------------------------------
// The suite: every kernel, every case, every invariant.

class HardCases : public ::testing::TestWithParam<std::string> {};

TEST_P(HardCases, EveryInvariantOnEveryCase) {
  const KernelInfo& kernel = find_kernel(GetParam());
  std::array<std::uint64_t, kInvariantCount> checked{};
  for (const HardCase& c : config().cases) {
    const KernelCaseResult r = run_hard_case(config(), c, kernel, FpMode::trap);
    for (int i = 0; i < kInvariantCount; ++i) {
      const InvariantResult& inv = r.invariants[static_cast<std::size_t>(i)];
      EXPECT_EQ(inv.failed, 0u) << "case " << c.name << ", invariant "
                                << invariant_name(static_cast<Invariant>(i)) << ": " << inv.failed
                                << " of " << inv.checked
                                << " checks failed; first: " << inv.first_failure;
      checked[static_cast<std::size_t>(i)] += inv.checked;
    }
    if (r.traversal) {  // a 6-connected walk was compared with the exact reference
      ASSERT_TRUE(r.near || r.explicit_rays) << c.name;
    }
  }
  // Not vacuous: every invariant that applies to this kind of kernel was checked somewhere.
  std::vector<Invariant> expected = {Invariant::finite, Invariant::threads, Invariant::fp,
                                     Invariant::replay, Invariant::refusal};
  if (kernel.space == IndexSpace::rays) {
    for (Invariant i :
         {Invariant::bounds, Invariant::steps, Invariant::exactly_once, Invariant::mirror}) {
      expected.push_back(i);
    }
    if (kernel.name != "full_scan") expected.push_back(Invariant::full_scan);
  } else if (kernel.trace != nullptr) {
    expected.push_back(Invariant::bounds);
    expected.push_back(Invariant::steps);
  }
  for (Invariant i : expected) {
    EXPECT_GT(checked[static_cast<std::size_t>(i)], 0u)
        << "invariant " << invariant_name(i) << " was never checked for " << kernel.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, HardCases, ::testing::ValuesIn(kernel_names()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

// ---------------------------------------------------------------------------------------------
// The config: strict, and covering the issue's list.

TEST(HardCasesConfig, CoversTheIssuesList) {
  const HardCaseConfig& c = config();
  std::set<IVec3> dirs;
  std::set<Dims> dims;
  bool corners8 = false, zero = false, negzero = false, float_denormal = false,
       double_denormal = false, far = false, far_pixels = false, limit_all_axes[3] = {};
  int mirror_sets = 0;
  bool ray_image_refusal = false;
  for (const HardCase& hc : c.cases) {
    dims.insert(hc.dims);
    for (const HardView& v : expand_views(hc)) dirs.insert(v.direction);
    corners8 = corners8 || (hc.volume.kind == "corners" && hc.volume.corners.size() == 8);
    mirror_sets += hc.mirror48 ? 1 : 0;
    far = far || (hc.far_origin && !hc.rays.empty());
    far_pixels = far_pixels || (hc.far_origin && !hc.directions.empty());
    for (const HardSetupLimit& l : hc.setup_limits) limit_all_axes[l.major_axis] = true;
    for (const HardRefusal& r : hc.refusals) {
      ray_image_refusal = ray_image_refusal || r.message.find("ray image") != std::string::npos;
    }
    for (const HardRay& r : hc.rays) {
      for (double v : r.direction) {
        zero = zero || (v == 0 && !std::signbit(v));
        negzero = negzero || (v == 0 && std::signbit(v));
        float_denormal = float_denormal || std::fpclassify(static_cast<float>(v)) == FP_SUBNORMAL;
        double_denormal = double_denormal || std::fpclassify(v) == FP_SUBNORMAL;
      }
    }
  }
  auto has = [&](const IVec3& d) { return dirs.count(d) != 0; };
  for (int a = 0; a < 3; ++a) {
    for (int s : {1, -1}) {
      IVec3 d{0, 0, 0};
      d[a] = s;
      EXPECT_TRUE(has(d)) << "axis direction " << a << " sign " << s;
    }
  }
  for (int signs = 0; signs < 8; ++signs) {
    EXPECT_TRUE(has({signs & 1 ? -1 : 1, signs & 2 ? -1 : 1, signs & 4 ? -1 : 1})) << signs;
  }
  bool major_tie = false, minor_tie = false, three_way = false, near20 = false, near30 = false;
  for (const IVec3& d : dirs) {
    std::array<std::int64_t, 3> m{std::abs(d[0]), std::abs(d[1]), std::abs(d[2])};
    std::sort(m.begin(), m.end(), std::greater<>());
    three_way = three_way || (m[0] == m[1] && m[1] == m[2] && m[0] > 1);
    major_tie = major_tie || (m[0] == m[1] && m[1] > m[2] && m[2] > 0);
    minor_tie = minor_tie || (m[0] > m[1] && m[1] == m[2] && m[2] > 0);
    near20 = near20 || std::abs(m[0] - (1 << 20)) <= 2;
    near30 = near30 || std::abs(m[0] - (std::int64_t{1} << 30)) <= 2;
  }
  EXPECT_TRUE(major_tie && minor_tie && three_way) << "two-way and three-way ties";
  EXPECT_TRUE(near20 && near30) << "components near 2^20 and 2^30";
  EXPECT_GE(mirror_sets, 3);
  EXPECT_TRUE(dims.count({1, 1, 1}) && dims.count({65536, 1, 1}) && dims.count({4096, 2, 2}));
  EXPECT_TRUE(std::any_of(dims.begin(), dims.end(), [](const Dims& d) {
    return d[0] == 1 && d[1] > 1 && d[2] == 1;
  })) << "a 1xNx1 volume";
  EXPECT_TRUE(corners8) << "the lone voxel in each of the 8 corners";
  EXPECT_TRUE(zero && negzero && float_denormal && double_denormal)
      << "explicit rays with +0, -0, float and double denormal components";
  EXPECT_TRUE(far && far_pixels) << "far origins";
  EXPECT_TRUE(limit_all_axes[0] && limit_all_axes[1] && limit_all_axes[2])
      << "the set-up limit with the major axis on x, y and z";
  EXPECT_TRUE(ray_image_refusal) << "the 2^32-ray image of 65536x1x1 under (1,1,1) is refused";
}

// A key nothing reads is an error naming its JSON path; so are bad values.
TEST(HardCasesConfig, UnreadKeysAndBadValuesAreErrors) {
  auto expect_error = [](nlohmann::json j, const std::string& path) {
    try {
      parse_hard_cases(j);
      ADD_FAILURE() << "accepted; expected an error at " << path;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.path(), path) << e.what();
    }
  };
  const nlohmann::json base = config_json();
  EXPECT_NO_THROW(parse_hard_cases(base));
  auto with = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = base;
    edit(j);
    return j;
  };
  expect_error(with([](auto& j) { j["bogus"] = 1; }), "/bogus");
  expect_error(with([](auto& j) { j["cases"][0]["directon"] = nlohmann::json::array(); }),
               "/cases/0/directon");
  expect_error(with([](auto& j) {
                 j["cases"][0]["volume"]["at"] = {0, 0, 0};
               }),
               "/cases/0/volume/at");  // not read for a random volume
  expect_error(with([](auto& j) { j["cases"][0]["directions"][0]["signs"] = 1; }),
               "/cases/0/directions/0/signs");
  nlohmann::json rays = base;
  for (std::size_t i = 0; i < rays["cases"].size(); ++i) {
    if (rays["cases"][i].contains("rays")) {
      rays["cases"][i]["rays"][1]["weight"] = 2;
      expect_error(rays, fmt::format("/cases/{}/rays/1/weight", i));
      break;
    }
  }
  expect_error(with([](auto& j) { j["cases"][0]["dims"] = {0, 5, 3}; }), "/cases/0/dims");
  expect_error(with([](auto& j) { j["cases"][1]["name"] = j["cases"][0]["name"]; }),
               "/cases/1/name");
  expect_error(with([](auto& j) { j["cases"][0]["volume"]["kind"] = "sphere"; }),
               "/cases/0/volume/kind");
  expect_error(with([](auto& j) {
                 j["cases"][0]["directions"][0] = {0, 0, 0};
               }),
               "/cases/0/directions/0");
  expect_error(with([](auto& j) { j.erase("grain"); }), "/grain");
}

TEST(HardCasesConfig, SetupLimitIsTight) {
  // w_max (X + 2Y + 2Z + 4) < 2^62 <= (w_max + 1) (X + 2Y + 2Z + 4), and the View agrees.
  for (const Dims& d :
       {Dims{4096, 2, 2}, Dims{12, 4, 4}, Dims{5, 12, 4}, Dims{1, 1, 1}, Dims{65536, 1, 1}}) {
    for (int axis = 0; axis < 3; ++axis) {
      const std::int64_t w = setup_limit_w(d, axis);
      IVec3 ok{0, 0, 0}, bad{0, 0, 0};
      ok[axis] = w;
      bad[axis] = -(w + 1);
      EXPECT_NO_THROW(View(d, ok)) << w;
      EXPECT_THROW(View(d, bad), std::invalid_argument) << w;
    }
  }
  EXPECT_EQ(setup_limit_w({12, 4, 4}, 0), (std::int64_t{1} << 57) - 1);
}

// A ray image or a screen past 2^28 entries is refused before allocating (65536x1x1 under
// (1,1,1): 2^32 rays, 48 GiB; its default screen, one pixel per voxel of the diagonal: 2^32
// pixels), not left to exhaust the machine.
TEST(HardCases, HugeImagesAreRefusedBeforeAllocating) {
  const Dims dims{65536, 1, 1};
  const View diagonal(dims, {1, 1, 1});
  EXPECT_EQ(diagonal.ray_count(), std::int64_t{1} << 32);
  Frame frame;
  try {
    prepare_frame(find_kernel("fr_ray"), diagonal, make_screen(diagonal, 5), frame);
    ADD_FAILURE() << "a 2^32-ray image was allocated";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("4294967296 rays"), std::string::npos) << e.what();
  }
  const View axis(dims, {0, 1, 0});
  const Screen huge = make_screen(axis);
  EXPECT_GT(huge.width, 65536);  // ceil of the diagonal
  EXPECT_THROW(prepare_frame(find_kernel("dda"), axis, huge, frame), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// The exact reference against an independent brute force: for every voxel, the ray (t >= 0)
// clipped to its closed cube by exact slabs.

Rational fraction(long num, long den) {
  Rational r(num, den);
  r.canonicalize();  // gmpxx does not reduce a fraction given as two integers
  return r;
}

struct BruteClass {
  std::set<IVec3> interior, boundary, touched;
};

BruteClass brute_force(const Dims& n, const RationalRay& ray) {
  BruteClass out;
  const Rational half = fraction(1, 2);
  for (std::int64_t z = 0; z < n[2]; ++z) {
    for (std::int64_t y = 0; y < n[1]; ++y) {
      for (std::int64_t x = 0; x < n[0]; ++x) {
        const IVec3 p{x, y, z};
        Rational t0 = 0;
        std::optional<Rational> t1;
        bool empty = false, open_inside = true;
        for (int a = 0; a < 3; ++a) {
          const Rational lo = Rational(p[a]) - half, hi = Rational(p[a]) + half;
          const Rational& o = ray.origin[a];
          const Rational& u = ray.direction[a];
          if (sgn(u) == 0) {
            if (o < lo || o > hi) empty = true;
            if (o == lo || o == hi) open_inside = false;
            continue;
          }
          Rational a0 = (lo - o) / u, a1 = (hi - o) / u;
          if (a0 > a1) std::swap(a0, a1);
          if (a0 > t0) t0 = a0;
          if (!t1 || a1 < *t1) t1 = a1;
        }
        if (empty || t0 > *t1) continue;
        if (t0 == *t1) {
          out.touched.insert(p);
        } else if (open_inside) {
          out.interior.insert(p);
        } else {
          out.boundary.insert(p);
        }
      }
    }
  }
  return out;
}

void expect_same(const Dims& n, const RationalRay& ray, const std::string& what) {
  const ExactTraversal e = exact_traversal(n, ray);
  const BruteClass b = brute_force(n, ray);
  const std::set<IVec3> interior(e.interior.begin(), e.interior.end());
  const std::set<IVec3> boundary(e.boundary.begin(), e.boundary.end());
  const std::set<IVec3> touched(e.touched.begin(), e.touched.end());
  EXPECT_EQ(interior.size(), e.interior.size()) << what << ": an interior voxel listed twice";
  EXPECT_EQ(interior, b.interior) << what;
  EXPECT_EQ(boundary, b.boundary) << what;
  EXPECT_EQ(touched, b.touched) << what;
  EXPECT_EQ(e.crossed, !b.interior.empty() || !b.boundary.empty()) << what;
  // Travel order: each interior voxel is a face or edge or corner neighbour of the previous one.
  for (std::size_t i = 1; i < e.interior.size(); ++i) {
    std::int64_t d = 0;
    for (int a = 0; a < 3; ++a) d = std::max(d, std::abs(e.interior[i][a] - e.interior[i - 1][a]));
    EXPECT_EQ(d, 1) << what << " step " << i;
  }
}

TEST(ExactTraversal, MatchesTheBruteForceOnRandomRationalRays) {
  std::mt19937_64 rng(61);
  const Dims n{5, 4, 3};
  auto coord = [&](std::int64_t extent) {  // quarters, often exactly on boundaries and corners
    return fraction(static_cast<long>(rng() % static_cast<std::uint64_t>(4 * (extent + 6))) - 12,
                    4);
  };
  std::size_t rays = 0, touched = 0, boundary = 0;
  for (int i = 0; i < 3000; ++i) {
    RationalRay r;
    for (int a = 0; a < 3; ++a) {
      r.origin[a] = coord(n[a]);
      r.direction[a] = fraction(static_cast<long>(rng() % 7) - 3, static_cast<long>(1 + rng() % 3));
    }
    if (sgn(r.direction[0]) == 0 && sgn(r.direction[1]) == 0 && sgn(r.direction[2]) == 0) continue;
    const ExactTraversal e = exact_traversal(n, r);
    touched += e.touched.size();
    boundary += e.boundary.size();
    ++rays;
    expect_same(n, r,
                fmt::format("ray {} o ({},{},{}) u ({},{},{})", i, r.origin[0].get_str(),
                            r.origin[1].get_str(), r.origin[2].get_str(), r.direction[0].get_str(),
                            r.direction[1].get_str(), r.direction[2].get_str()));
    if (HasFailure()) return;
  }
  EXPECT_GT(rays, 2500u);
  EXPECT_GT(touched, 300u);   // the quarters produce edge and corner crossings
  EXPECT_GT(boundary, 200u);  // and rays in faces
}

TEST(ExactTraversal, MatchesTheBruteForceOnDoublesTinyAndHuge) {
  const Dims n{6, 5, 4};
  const double tiny = std::numeric_limits<double>::denorm_min();
  const std::vector<std::pair<Vec3, Vec3>> rays = {
      {{-2, 2.5, 1.5}, {1, tiny, -tiny}},
      {{-2, 2.5, 1.5}, {1, 1e-310, -5e-324}},
      {{-2, 2.5, 1.5}, {1, 0, -0.0}},
      {{-1048576.25, 2.5, 1.5}, {1, 3e-7, 0}},
      {{-1048576.0 * 0.57735, -1048576.0 * 0.57735, -1048576.0 * 0.57735},
       {0.57735, 0.57735, 0.57735}},
      {{0.1, 0.2, 0.3}, {0.3, -0.2, 0.7}},
      {{2, 2, 2}, {1, 2, 3}},
      {{-1.5, -1.5, -1.5}, {1, 1, -1}},
  };
  for (const auto& [o, u] : rays) {
    expect_same(n, rational_ray(o, u),
                fmt::format("o ({},{},{}) u ({},{},{})", o[0], o[1], o[2], u[0], u[1], u[2]));
  }
}

TEST(ExactTraversal, HandComputedCases) {
  // The main diagonal of a 4^3 volume through the corners (i + 1/2)^3: 4 interior voxels, and at
  // each of the 3 inner corners the 6 other voxels around it touched in that point.
  ExactTraversal e = exact_traversal({4, 4, 4}, rational_ray({-1.5, -1.5, -1.5}, {1, 1, 1}));
  EXPECT_EQ(e.interior, (std::vector<IVec3>{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}}));
  EXPECT_TRUE(e.boundary.empty());
  EXPECT_EQ(e.touched.size(), 18u);
  // Along the internal face y = 2.5: both sides, 12 boundary voxels, nothing interior.
  e = exact_traversal({6, 5, 4}, rational_ray({-2, 2.5, 1}, {1, 0, 0}));
  EXPECT_TRUE(e.interior.empty());
  EXPECT_EQ(e.boundary.size(), 12u);
  // Along an internal edge: the four voxels around it, 24.
  e = exact_traversal({6, 5, 4}, rational_ray({-2, 2.5, 1.5}, {1, 0, 0}));
  EXPECT_EQ(e.boundary.size(), 24u);
  // Along the box edge: only the one voxel inside per x.
  e = exact_traversal({6, 5, 4}, rational_ray({-3, -0.5, -0.5}, {1, 0, 0}));
  EXPECT_EQ(e.boundary.size(), 6u);
  // Just outside a face: nothing.
  e = exact_traversal({6, 5, 4}, rational_ray({-2, std::nextafter(-0.5, -1.0), 1}, {1, 0, 0}));
  EXPECT_FALSE(e.crossed);
  EXPECT_TRUE(e.interior.empty() && e.boundary.empty() && e.touched.empty());
  // Grazing the box edge (x, y) = (-1/2, -1/2): a point only.
  e = exact_traversal({6, 5, 4}, rational_ray({-1.5, 0.5, 1}, {1, -1, 0}));
  EXPECT_FALSE(e.crossed);
  EXPECT_EQ(e.touched, (std::vector<IVec3>{{0, 0, 1}}));
  // A denormal component on a boundary decides the side: y grows from 2.5, so row 3.
  e = exact_traversal({6, 5, 4}, rational_ray({-2, 2.5, 1.5}, {1, 5e-324, -5e-324}));
  ASSERT_EQ(e.interior.size(), 6u);
  for (const IVec3& p : e.interior) EXPECT_EQ(p[1] * 10 + p[2], 31);
  // compare_traversal: a walk that takes the lower side of the face and adds a stray voxel.
  e = exact_traversal({6, 5, 4}, rational_ray({-2, 2.5, 1}, {1, 0, 0}));
  std::vector<IVec3> walk;
  for (std::int64_t x = 0; x < 6; ++x) walk.push_back({x, 2, 1});
  walk.push_back({0, 0, 0});
  const TraversalMismatch m = compare_traversal(e, walk);
  EXPECT_EQ(m.missed, 6u);
  EXPECT_EQ(m.missed_interior, 0u);
  EXPECT_EQ(m.extra, 1u);
  EXPECT_EQ(m.extra_untouched, 1u);
  EXPECT_TRUE(m.errors());
}

// ---------------------------------------------------------------------------------------------
// The trap machinery: a trapped exception kills, in the calling thread and in a oneTBB worker.

bool died_of_fp_trap(int status) {
  // SIGFPE after our handler printed what ran; under ASan its own FPE report may exit non-zero.
  return (WIFSIGNALED(status) && WTERMSIG(status) == SIGFPE) ||
         (WIFEXITED(status) && WEXITSTATUS(status) != 0);
}

double divide(double a, double b) {
  volatile double x = a, y = b;
  return x / y;
}

// The body runs on two threads at once; the one that is not the arena's master divides by zero.
void divide_in_a_worker() {
  std::atomic<int> arrived{0};
  std::atomic<bool> divided{false};
  tbb::parallel_for(
      tbb::blocked_range<int>(0, 2, 1),
      [&](const tbb::blocked_range<int>&) {
        ++arrived;
        const auto t0 = std::chrono::steady_clock::now();
        while (arrived.load() < 2 &&
               std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
          std::this_thread::yield();
        }
        if (tbb::this_task_arena::current_thread_index() != 0) {
          divided = true;
          volatile double r = divide(1.0, 0.0);
          (void)r;
        }
      },
      tbb::simple_partitioner());
  if (!divided) std::fprintf(stderr, "no worker joined\n");
}

TEST(HardCasesDeathTest, TrapsFireInTheCallingThread) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        set_fp_breadcrumb("the calling-thread self-test");
        enable_fp_traps(true);
        volatile double r = divide(1.0, 0.0);
        (void)r;
        std::exit(0);
      },
      died_of_fp_trap, "floating-point trap|FPE");
}

TEST(HardCasesDeathTest, TrapsFireInTbbWorkersOfTheTwoThreadRun) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        set_fp_breadcrumb("the worker self-test");
        run_two_threads(FpMode::trap, divide_in_a_worker);
        std::exit(0);
      },
      died_of_fp_trap, "floating-point trap|FPE");
  // The same body without traps survives: the death above is the trap's.
  EXPECT_EXIT(
      {
        run_two_threads(FpMode::flags, divide_in_a_worker);
        std::exit(0);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(HardCases, NeverBuiltWithFastMath) {
#ifdef __FAST_MATH__
  FAIL() << "tests built with -ffast-math";
#endif
  EXPECT_FALSE(harness_built_with_fast_math());
  const std::string flags = harness_compile_flags();
  EXPECT_NE(flags.find("-fno-fast-math"), std::string::npos) << flags;
  EXPECT_EQ(flags.find("-ffast-math"), std::string::npos) << flags;
  EXPECT_EQ(flags.find("-Ofast"), std::string::npos) << flags;
  // -ffast-math anywhere in the link would bring crtfastmath.o: flush-to-zero and
  // denormals-are-zero for the whole process, which the denormal cases depend on.
  volatile float tiny = 1e-40f;
  EXPECT_NE(tiny * 1.0f, 0.0f);
  EXPECT_EQ(std::fpclassify(tiny * 1.0f), FP_SUBNORMAL);
  volatile double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(nan + 1.0));
#if defined(__x86_64__) || defined(__i386__)
  constexpr unsigned kFtzDaz = 0x8040;  // MXCSR bits 15 (FTZ) and 6 (DAZ)
  EXPECT_EQ(_mm_getcsr() & kFtzDaz, 0u);
  std::atomic<unsigned> worker_csr{0};
  std::atomic<bool> seen{false};
  run_two_threads(FpMode::flags, [&] {
    tbb::parallel_for(0, 64, [&](int) {
      worker_csr |= _mm_getcsr() & kFtzDaz;
      seen = true;
    });
  });
  EXPECT_TRUE(seen);
  EXPECT_EQ(worker_csr.load(), 0u);
#endif
}

// ---------------------------------------------------------------------------------------------
// The DDA on exact inputs, and what its trace records.

// Rays whose inputs are exact dyadic numbers (after the trace normalizes a non-unit direction):
// the correctly rounded t = (b - o) / u of both DDA kernels order every crossing right, so against
// the exact traversal of their own inputs they differ only where geometry forces it (touched
// voxels at ties, one side of a face). For the float kernel on +0, -0 and denormals this also
// guards the GCC 12.2 miscompilation that made its trace record the unrounded double input
// (17 interior voxels "skipped" before kernels/dda.cpp read them through a volatile).
TEST(HardCasesDda, ExactInputsAreWalkedExactly) {
  for (const char* name : {"dda", "dda_f64"}) {
    for (const char* c : {"float_corners_and_faces", "float_zero_negzero_denormal"}) {
      const KernelCaseResult r =
          run_hard_case(config(), find_case(c), find_kernel(name), FpMode::trap);
      ASSERT_TRUE(r.explicit_rays) << name << " " << c;
      EXPECT_FALSE(r.explicit_rays->own.errors())
          << name << " " << c << ": " << r.explicit_rays->own.missed_interior
          << " interior voxels skipped, " << r.explicit_rays->own.extra_untouched
          << " untouched voxels visited, " << r.explicit_rays->own.repeats << " repeats";
      EXPECT_GT(r.explicit_rays->own.missed + r.explicit_rays->own.extra, 0u)
          << name << " " << c << ": the forced tie and face differences must show up";
    }
  }
}

TEST(HardCasesDda, FloatTraceRecordsTheRoundedInputs) {
  const Dims dims{6, 5, 4};
  const Volume volume(dims, DType::u8);
  const View view(dims, {1, 0, 0});
  const Screen screen = make_screen(view, 1);
  const KernelInput in{volume, view, screen, RenderParams{}};
  RayTrace tr;
  const Vec3 o{0.1, 2.3, -1.7}, u{0.6, 0.8, -1e-310};  // unit: used as given
  find_kernel("dda").trace(in, o, u, tr);
  for (int i = 0; i < 3; ++i) {
    volatile float of = static_cast<float>(o[i]), uf = static_cast<float>(u[i]);
    EXPECT_EQ(tr.origin[i], static_cast<double>(of)) << i;
    EXPECT_EQ(tr.direction[i], static_cast<double>(uf)) << i;
  }
  find_kernel("dda_f64").trace(in, o, u, tr);
  EXPECT_EQ(tr.origin, o);
  EXPECT_EQ(tr.direction, u);
}

// ---------------------------------------------------------------------------------------------
// Mutants: the invariants catch a broken kernel (the suite can fail).

void fr_ray_off_by_one(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& c) {
  find_kernel("fr_ray").run(in, tile, out, c);
  for (std::int64_t k1 = tile.r0; k1 < tile.r1; ++k1) {
    for (std::int64_t k2 = tile.c0; k2 < tile.c1; ++k2) {
      const std::size_t i = out.rays->at(k1, k2);
      // A wrong depth only where the direction's first component is negative: breaks the mirror.
      if (out.rays->depth[i] >= 0 && in.view.direction()[0] < 0) out.rays->depth[i] += 1;
    }
  }
}

void dda_with_nan(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& c) {
  find_kernel("dda").run(in, tile, out, c);
  if (tile.r0 == 0 && tile.c0 == 0) out.screen->value[0] = std::numeric_limits<float>::quiet_NaN();
}

void dda_skip_trace(const KernelInput& in, const Vec3& o, const Vec3& u, RayTrace& tr) {
  find_kernel("dda").trace(in, o, u, tr);
  if (tr.voxels.size() > 3) {  // drop a voxel: a hole and a broken walk
    tr.voxels.erase(tr.voxels.begin() + 2);
    tr.t.erase(tr.t.begin() + 2);
    tr.step_axis.erase(tr.step_axis.begin() + 2);
  }
}

TEST(HardCasesMutants, AWrongDepthBreaksExactlyOnceFullScanAndMirror) {
  KernelInfo mutant = find_kernel("fr_ray");
  mutant.name = "fr_ray_mutant";
  mutant.run = &fr_ray_off_by_one;
  const KernelCaseResult r =
      run_hard_case(config(), find_case("mirror48_distinct"), mutant, FpMode::trap);
  EXPECT_GT(r.at(Invariant::exactly_once).failed, 0u);
  EXPECT_GT(r.at(Invariant::full_scan).failed, 0u);
  EXPECT_GT(r.at(Invariant::mirror).failed, 0u);
  EXPECT_EQ(r.at(Invariant::threads).failed, 0u);  // deterministic, however wrong
  EXPECT_NE(
      r.at(Invariant::mirror).first_failure.find("kernel fr_ray_mutant case mirror48_distinct"),
      std::string::npos)
      << r.at(Invariant::mirror).first_failure;
}

TEST(HardCasesMutants, ANanAndAHoleAreCaught) {
  KernelInfo nan = find_kernel("dda");
  nan.name = "dda_nan";
  nan.run = &dda_with_nan;
  KernelCaseResult r = run_hard_case(config(), find_case("axes_both_signs"), nan, FpMode::trap);
  EXPECT_GT(r.at(Invariant::finite).failed, 0u);
  KernelInfo hole = find_kernel("dda");
  hole.name = "dda_hole";
  hole.trace = &dda_skip_trace;
  r = run_hard_case(config(), find_case("float_corners_and_faces"), hole, FpMode::trap);
  EXPECT_GT(r.at(Invariant::replay).failed, 0u);
  ASSERT_TRUE(r.explicit_rays);
  EXPECT_GT(r.explicit_rays->own.missed_interior, 0u);
}

}  // namespace
}  // namespace drc
