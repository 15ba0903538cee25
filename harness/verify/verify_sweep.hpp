// The exactly-once sweep of `drc verify` and of ctest: random integer directions spread over all
// 48 sign/axis cases plus the special ones (axes, exact diagonals, zero components, components
// near 2^20), on random non-cubic dims including 1x1x1, 1xNx1 and thin slabs, random volumes and
// thresholds, both visit-all and first-hit modes, checked by the shared verifier.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "harness/core/kernel.hpp"
#include "harness/render/render.hpp"

namespace drc {

struct VerifyCase {
  IVec3 direction;
  Dims dims;
  double fill;  // fraction of object voxels
  double threshold;
  std::uint64_t seed;  // of the random volume
};

/// The special directions followed by `random_count` random ones, each paired with dims.
std::vector<VerifyCase> verify_cases(std::size_t random_count, std::uint64_t seed);

/// Random uint8 volume: each voxel >= 128 with probability `fill`, else below; deterministic.
Volume random_volume(const Dims& dims, double fill, std::uint64_t seed);

struct VerifySweepResult {
  std::size_t cases = 0, checks = 0, failures = 0;
  std::vector<std::string> failure_messages;  // first few, replayable
  std::uint64_t voxels_checked = 0;
};

/// Runs every case through every given ray-space kernel in both modes. Progress goes to
/// `progress(done, total)` if set.
VerifySweepResult run_verify_sweep(
    const std::vector<const KernelInfo*>& kernels, const std::vector<VerifyCase>& cases,
    const ParallelOptions& parallel,
    const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace drc
