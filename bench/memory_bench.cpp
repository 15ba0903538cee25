// Memory micro-benchmarks: what a voxel costs by access pattern, and what the machine can read.
//
//   bandwidth/<bytes>/threads:<T>    the read bound: a working set of <bytes> read with wide vector
//       loads (GCC vector extension of the machine's widest registers, -march=native) into eight
//       independent accumulators, so neither the add latency nor the loop limits the rate; each of
//       T threads reads its own contiguous part. Sizes in L2 (256 KiB), in L3 (4 MiB) and in
//       DRAM (1 GiB), 1 and 2 threads; wall clock. tools/performance.sh records it as
//       results/performance_bandwidth.json, the bound every performance target and plot uses
//       (the best of the repetitions is the bound: a bound is what the machine can do).
//   voxel_cost/<pattern>/<n>         the cost per voxel of deciding "object or not" for every voxel
//       of an empty n^3 uint8 volume (one pass, 1 thread), by access pattern:
//         fr_walk_x    FR rays walked as fr_ray walks them (harness/core/fr_walk.hpp), direction
//                      (9, 2, 1): the major axis is memory's fastest, steps are +1 with carries;
//         fr_walk_z    the same walk along (1, 2, 9): every step strides n^2 bytes, each voxel
//                      its own cache line (the strided walk of fr_ray's bad views);
//         scan_scalar  memory order, one load and one compare per voxel, not vectorized (what the
//                      paper's "volume" did per voxel, without its arithmetic);
//         scan_vector  memory order, 64-voxel blocks OR-reduced with vector compares (full_scan's
//                      empty-block test).
//       n = 32 (32 KiB, in L1/L2), 64 (256 KiB, L2), 256 (16 MiB, L3 or beyond), 512 (128 MiB,
//       DRAM). The counter ns/voxel is the time per voxel. tools/paper_table.sh records it as
//       results/voxel_cost.json; the paper table's notes cite it for "a strided load costs more
//       than a streamed one" (issue 16).
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "harness/core/fr_walk.hpp"
#include "harness/core/view.hpp"

namespace drc {
namespace {

#if defined(__AVX512F__)
constexpr std::size_t kVectorBytes = 64;
#elif defined(__AVX__)
constexpr std::size_t kVectorBytes = 32;
#else
constexpr std::size_t kVectorBytes = 16;
#endif
using Vec = std::uint64_t __attribute__((vector_size(kVectorBytes)));
constexpr std::size_t kAccumulators = 8;

// One buffer per size, allocated aligned and written once (so every page is mapped).
const Vec* buffer(std::size_t bytes) {
  static std::map<std::size_t, std::unique_ptr<Vec[]>> cache;
  auto& slot = cache[bytes];
  if (!slot) {
    const std::size_t count = bytes / sizeof(Vec);
    slot.reset(new Vec[count]);
    for (std::size_t i = 0; i < count; ++i) {
      Vec v{};
      v[0] = i;
      slot[i] = v;
    }
  }
  return slot.get();
}

// Reads count vectors into eight accumulators; the sum keeps the compiler from dropping a load.
std::uint64_t read_vectors(const Vec* p, std::size_t count) {
  Vec a[kAccumulators] = {};
  for (std::size_t i = 0; i + kAccumulators <= count; i += kAccumulators) {
    for (std::size_t k = 0; k < kAccumulators; ++k) a[k] += p[i + k];
  }
  Vec s{};
  for (const Vec& v : a) s += v;
  std::uint64_t out = 0;
  for (std::size_t k = 0; k < kVectorBytes / 8; ++k) out += s[k];
  return out;
}

void bandwidth(benchmark::State& state, std::size_t bytes) {
  static std::mutex setup;
  const Vec* data;
  {
    const std::scoped_lock lock(setup);
    data = buffer(bytes);
  }
  const std::size_t count = bytes / sizeof(Vec);
  const auto threads = static_cast<std::size_t>(state.threads());
  const auto t = static_cast<std::size_t>(state.thread_index());
  const std::size_t part = count / threads / kAccumulators * kAccumulators;
  for (auto _ : state) benchmark::DoNotOptimize(read_vectors(data + t * part, part));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(part * sizeof(Vec)));
}

// --- voxel_cost -----------------------------------------------------------------------------

const std::vector<std::uint8_t>& empty_volume(std::int64_t n) {
  static std::map<std::int64_t, std::vector<std::uint8_t>> cache;
  auto& v = cache[n];
  if (v.empty()) v.assign(static_cast<std::size_t>(n * n * n), 0);
  return v;
}

// Every FR ray of the view walked front to back to its exit, each voxel tested (visit-all).
std::uint64_t fr_walk_all(const View& view, const std::uint8_t* voxels, std::uint64_t& tested) {
  std::uint64_t objects = 0;
  for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
    for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
      const RaySpan span = view.ray_span(k1, k2);
      if (span.empty()) continue;
      FrWalker walk(view, k1, k2, span.entry);
      for (;;) {
        ++tested;
        objects += voxels[walk.index] >= 1 ? 1 : 0;
        if (walk.x == span.exit) break;
        walk.step();
      }
    }
  }
  return objects;
}

__attribute__((optimize("no-tree-vectorize"))) std::uint64_t scan_scalar(const std::uint8_t* v,
                                                                         std::size_t count) {
  std::uint64_t objects = 0;
  for (std::size_t i = 0; i < count; ++i) {
    objects += v[i] >= 1 ? 1 : 0;
    benchmark::ClobberMemory();  // one load and one compare per voxel, in order
  }
  return objects;
}

std::uint64_t scan_vector(const std::uint8_t* v, std::size_t count) {
  std::uint64_t blocks = 0;
  for (std::size_t i = 0; i + 64 <= count; i += 64) {
    std::uint8_t any = 0;
    for (std::size_t k = 0; k < 64; ++k) any |= v[i + k] >= 1 ? 1 : 0;
    blocks += any;
  }
  return blocks;
}

void voxel_cost(benchmark::State& state, const char* pattern, std::int64_t n) {
  const std::vector<std::uint8_t>& volume = empty_volume(n);
  const std::string p = pattern;
  const View view_x({n, n, n}, {9, 2, 1}), view_z({n, n, n}, {1, 2, 9});
  std::uint64_t voxels = 0;
  for (auto _ : state) {
    std::uint64_t tested = 0;
    if (p == "fr_walk_x") {
      benchmark::DoNotOptimize(fr_walk_all(view_x, volume.data(), tested));
    } else if (p == "fr_walk_z") {
      benchmark::DoNotOptimize(fr_walk_all(view_z, volume.data(), tested));
    } else if (p == "scan_scalar") {
      benchmark::DoNotOptimize(scan_scalar(volume.data(), volume.size()));
      tested = volume.size();
    } else {
      benchmark::DoNotOptimize(scan_vector(volume.data(), volume.size()));
      tested = volume.size();
    }
    voxels = tested;
  }
  state.counters["ns/voxel"] = benchmark::Counter(
      static_cast<double>(voxels) * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["voxels"] = static_cast<double>(voxels);
}

void add_min(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics(
      "min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
  b->ComputeStatistics(
      "max", [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); });
}

struct Registrar {
  Registrar() {
    const std::pair<const char*, std::size_t> sizes[] = {{"L2", std::size_t{256} << 10},
                                                         {"L3", std::size_t{4} << 20},
                                                         {"DRAM", std::size_t{1} << 30}};
    for (const auto& [level, bytes] : sizes) {
      for (int threads : {1, 2}) {
        const std::string name = fmt::format("bandwidth/{}/{}", level, bytes);
        add_min(benchmark::RegisterBenchmark(name.c_str(),
                                             [b = bytes](benchmark::State& s) { bandwidth(s, b); })
                    ->Threads(threads)
                    ->UseRealTime()
                    ->Unit(benchmark::kMicrosecond));
      }
    }
    for (const char* pattern : {"fr_walk_x", "fr_walk_z", "scan_scalar", "scan_vector"}) {
      for (std::int64_t n : {32, 64, 256, 512}) {
        const std::string name = fmt::format("voxel_cost/{}/{}", pattern, n);
        add_min(benchmark::RegisterBenchmark(
                    name.c_str(), [=](benchmark::State& s) { voxel_cost(s, pattern, n); })
                    ->UseRealTime()
                    ->Unit(benchmark::kMillisecond));
      }
    }
  }
};
const Registrar registrar;

}  // namespace
}  // namespace drc
