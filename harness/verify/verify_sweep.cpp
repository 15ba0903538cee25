#include "harness/verify/verify_sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <random>

#include "harness/verify/verify_frame.hpp"

namespace drc {

Volume random_volume(const Dims& dims, double fill, std::uint64_t seed) {
  Volume v(dims, DType::u8);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto* data = v.data<std::uint8_t>();
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) {
    const bool object = uni(rng) < fill;
    data[i] = static_cast<std::uint8_t>(object ? 128 + rng() % 128 : rng() % 128);
  }
  return v;
}

std::vector<VerifyCase> verify_cases(std::size_t random_count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto pick_dims = [&](std::size_t i) -> Dims {
    static const std::vector<Dims> special = {{1, 1, 1},   {1, 7, 1},   {1, 1, 9},  {6, 1, 1},
                                              {16, 16, 1}, {1, 12, 12}, {9, 2, 15}, {3, 11, 5}};
    if (i % 4 == 0) return special[(i / 4) % special.size()];
    auto r = [&](int hi) { return static_cast<std::int64_t>(1 + rng() % hi); };
    return {r(13), r(13), r(13)};
  };
  std::vector<IVec3> dirs = {{1, 0, 0},
                             {-1, 0, 0},
                             {0, 1, 0},
                             {0, -1, 0},
                             {0, 0, 1},
                             {0, 0, -1},
                             {1, 1, 1},
                             {-1, 1, -1},
                             {1, 1, 0},
                             {0, -1, 1},
                             {2, 2, 1},
                             {-2, 1, 2},
                             {1, -2, -2},
                             {3, 0, 7},
                             {0, 5, -5},
                             {1 << 20, (1 << 20) - 1, 3},
                             {-(1 << 20), 1, (1 << 20) + 1},
                             {(1 << 20) + 7, -(1 << 19), 0},
                             {5, 0, 0},
                             {0, 0, -9}};
  // Random directions cycling through the 48 sign/axis cases: sorted magnitudes |a|>=|b|>=|c|,
  // placed by one of 6 permutations, with one of 8 sign patterns.
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (std::size_t i = 0; i < random_count; ++i) {
    const int cls = static_cast<int>(i % 48);
    const std::int64_t scales[] = {4, 16, 1000, 1 << 20};
    const std::int64_t scale = scales[rng() % 4];
    std::array<std::int64_t, 3> mag{};
    for (auto& m : mag) m = static_cast<std::int64_t>(rng() % (scale + 1));
    if (rng() % 8 == 0) mag[rng() % 3] = 0;  // a zero component now and then
    std::sort(mag.begin(), mag.end(), std::greater<>());
    if (mag[0] == 0) mag[0] = 1;
    IVec3 d{};
    for (int k = 0; k < 3; ++k) d[perms[cls / 8][k]] = mag[k];
    for (int k = 0; k < 3; ++k) {
      if ((cls >> k) & 1) d[k] = -d[k];
    }
    dirs.push_back(d);
  }
  std::vector<VerifyCase> cases;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double fills[] = {0.0, 0.02, 0.1, 0.4, 1.0};
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    VerifyCase c;
    c.direction = dirs[i];
    c.dims = pick_dims(i);
    c.fill = fills[rng() % 5];
    c.threshold = (rng() % 3 == 0) ? 128.0 + static_cast<double>(rng() % 100) : 128.0;
    c.seed = rng();
    cases.push_back(c);
  }
  return cases;
}

VerifySweepResult run_verify_sweep(const std::vector<const KernelInfo*>& kernels,
                                   const std::vector<VerifyCase>& cases,
                                   const ParallelOptions& parallel,
                                   const std::function<void(std::size_t, std::size_t)>& progress) {
  VerifySweepResult result;
  result.cases = cases.size();
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const VerifyCase& vc = cases[i];
    const Volume volume = random_volume(vc.dims, vc.fill, vc.seed);
    const View view(vc.dims, vc.direction);
    const Screen screen = make_screen(view, 8);
    for (const KernelInfo* kernel : kernels) {
      // Kernels with a preparation run twice: prepared (fr_slice: its slice layout, with
      // empty-space skipping on, so tested + skipped coverage is checked) and bare.
      for (bool prepared_run : {false, true}) {
        if (prepared_run && kernel->prepare == nullptr) continue;
        for (bool early : {false, true}) {
          RenderParams params;
          params.threshold = vc.threshold;
          params.early_termination = early;
          const std::shared_ptr<const void> prepared =
              prepared_run ? prepare_kernel(*kernel, volume, view, params) : nullptr;
          const KernelInput in{volume, view, screen, params, prepared.get()};
          const FrameVerdict verdict = verify_frame(*kernel, in, parallel, nullptr);
          ++result.checks;
          result.voxels_checked += volume.voxel_count();
          if (!verdict.ok) {
            ++result.failures;
            if (result.failure_messages.size() < 10) {
              result.failure_messages.push_back(fmt::format(
                  "{}{} (seed {} fill {} {})", verdict.message, prepared_run ? " (prepared)" : "",
                  vc.seed, vc.fill, early ? "first-hit" : "visit-all"));
            }
          }
        }
      }
    }
    if (progress) progress(i + 1, cases.size());
  }
  return result;
}

}  // namespace drc
