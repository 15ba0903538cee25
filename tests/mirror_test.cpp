// The 48 symmetric cases (fr-lines.md §1: "the 48 symmetric cases collapse to one").
//
// What is asserted, and why it is exact. Take a normalized volume N (dims X, Y, Z) and magnitudes
// w > a1, a2 (w the unique maximum). For each of the 48 cases pick an axis placement
// (sigma0, sigma1, sigma2) and signs; build the original direction d[sigma0] = +-w,
// d[sigma1] = +-a1, d[sigma2] = +-a2 and the original volume V(p) = N(q), q_r = p[sigma_r] or
// n - 1 - p[sigma_r] where axis sigma_r is flipped. The View of (dims, d) then has major axis
// sigma0 (w is the unique max, so the tie rule plays no part), its normalization undoes exactly the
// flips of the axes whose component is negative, and its Y, Z are sigma1, sigma2 in increasing
// index order. So its normalized volume is N (or N with y and z transposed when sigma1 > sigma2),
// its w, a1, a2, c are the canonical ones (or a1, a2 swapped), and since rays, spans, walks and
// depths are all defined on normalized coordinates, the ray image is the canonical one bit for bit
// (depth, hit_x, value), transposed (k1 <-> k2) when sigma1 > sigma2; counters are equal.
// c = floor(w/2) plays no part: F1, F2 are evaluated on the same normalized x in both cases. (A
// definition rounding in original coordinates would break this for even w, where c rounds halves
// up.)
//
// Where the correspondence is NOT the plain one:
// - A zero component: its sign is + whatever the volume flip, so flipping that axis mirrors the
//   normalized volume along it. With a = 0, F = 0 and the ray index is k = -y, so the image is the
//   canonical one with that k reversed: k -> k_min + k_max - k (depth has a * y = 0: unchanged).
//   Asserted below.
// - A tie of the major magnitude with a minor one, e.g. |d| = (5, 5, 2): the lower index becomes
//   major, so swapping the two tied axes' contents changes which content axis is major; the
//   rays are then other digital lines (z = F2(x + k1) - k2 is an FR line with another offset), and
//   there is no ray-to-ray correspondence. What stays exact: the 8 sign flips at fixed placement
//   (asserted), and exactly-once for every placement (fr_ray_test). For the full diagonal (w, w, w)
//   every ray is an exact diagonal and the depth floor(x + y + z + c/w) is symmetric, so the 48
//   cases give the same multiset of (depth, value) hits (asserted).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/verify_sweep.hpp"

namespace drc {
namespace {

constexpr std::array<std::array<int, 3>, 6> kPlacements = {
    {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};

struct Case {
  Dims dims;
  IVec3 dir;
  Volume volume;
};

// Case (placement, signs) of canonical content N (normalized dims cn) and magnitudes m.
Case make_case(const Volume& N, const std::array<std::int64_t, 3>& m, int placement, int signs) {
  const auto& sigma = kPlacements[static_cast<std::size_t>(placement)];
  const Dims& cn = N.dims();
  Case c;
  for (int r = 0; r < 3; ++r) {
    const int axis = sigma[static_cast<std::size_t>(r)];
    c.dims[axis] = cn[r];
    c.dir[axis] =
        ((signs >> axis) & 1) ? -m[static_cast<std::size_t>(r)] : m[static_cast<std::size_t>(r)];
  }
  c.volume = Volume(c.dims, N.dtype());
  for (std::int64_t p2 = 0; p2 < c.dims[2]; ++p2) {
    for (std::int64_t p1 = 0; p1 < c.dims[1]; ++p1) {
      for (std::int64_t p0 = 0; p0 < c.dims[0]; ++p0) {
        const IVec3 p{p0, p1, p2};
        IVec3 q{};
        for (int r = 0; r < 3; ++r) {
          const int axis = sigma[static_cast<std::size_t>(r)];
          q[r] = ((signs >> axis) & 1) ? c.dims[axis] - 1 - p[axis] : p[axis];
        }
        c.volume.set(c.volume.index(p), N.value(N.index(q)));
      }
    }
  }
  return c;
}

Frame render(const Volume& volume, const View& view, bool early) {
  const Screen screen = make_screen(view, 8);
  RenderParams params;
  params.threshold = 128.0;
  params.early_termination = early;
  return render_frame(find_kernel("fr_ray"), {volume, view, screen, params}, ParallelOptions{});
}

std::string case_name(const Case& c, int placement, int signs) {
  return fmt::format("placement {} signs {} dir ({},{},{}) dims {}x{}x{}", placement, signs,
                     c.dir[0], c.dir[1], c.dir[2], c.dims[0], c.dims[1], c.dims[2]);
}

void check_all_48(const std::array<std::int64_t, 3>& m, std::uint64_t seed) {
  const Dims cn{11, 7, 5};
  const Volume N = random_volume(cn, 0.08, seed);
  const View canon_view(cn, {m[0], m[1], m[2]});
  const std::string base = fmt::format("magnitudes ({},{},{}) canonical dims 11x7x5 volume seed {}",
                                       m[0], m[1], m[2], seed);
  for (bool early : {true, false}) {
    const Frame canon = render(N, canon_view, early);
    ASSERT_GT(canon.counters.rays_hit, 10u) << base;
    for (int placement = 0; placement < 6; ++placement) {
      for (int signs = 0; signs < 8; ++signs) {
        const Case c = make_case(N, m, placement, signs);
        const View view(c.dims, c.dir);
        const std::string ctx =
            base + " " + case_name(c, placement, signs) + (early ? " first-hit" : " visit-all");
        const auto& sigma = kPlacements[static_cast<std::size_t>(placement)];
        ASSERT_EQ(view.major(), sigma[0]) << ctx;
        const bool transposed = sigma[1] > sigma[2];
        // Canonical role (1 = a1, 2 = a2) of the view's k1 and k2, and whether that k is reversed
        // (a zero component whose axis was flipped in the volume but not in the direction).
        const int role_of_k1 = transposed ? 2 : 1;
        const int role_of_k2 = transposed ? 1 : 2;
        auto reversed = [&](int role) {
          const int axis = sigma[static_cast<std::size_t>(role)];
          return m[static_cast<std::size_t>(role)] == 0 && ((signs >> axis) & 1);
        };
        ASSERT_EQ(view.a1(), m[static_cast<std::size_t>(role_of_k1)]) << ctx;
        ASSERT_EQ(view.a2(), m[static_cast<std::size_t>(role_of_k2)]) << ctx;
        const Frame got = render(c.volume, view, early);
        EXPECT_TRUE(got.counters == canon.counters) << ctx << ": counters differ";
        const RayImage& a = got.rays;
        const RayImage& b = canon.rays;
        ASSERT_EQ(a.rows, transposed ? b.cols : b.rows) << ctx;
        ASSERT_EQ(a.cols, transposed ? b.rows : b.cols) << ctx;
        std::array<std::int64_t, 3> kmin{0, b.k1_min, b.k2_min};
        std::array<std::int64_t, 3> kmax{0, b.k1_min + b.rows - 1, b.k2_min + b.cols - 1};
        int bad = 0;
        for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max() && bad < 3; ++k1) {
          for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max() && bad < 3; ++k2) {
            std::array<std::int64_t, 3> ck{};
            ck[static_cast<std::size_t>(role_of_k1)] = k1;
            ck[static_cast<std::size_t>(role_of_k2)] = k2;
            for (int role : {1, 2}) {
              const auto r = static_cast<std::size_t>(role);
              if (reversed(role)) ck[r] = kmin[r] + kmax[r] - ck[r];
            }
            const std::size_t i = a.at(k1, k2), j = b.at(ck[1], ck[2]);
            if (a.depth[i] != b.depth[j] || a.hit_x[i] != b.hit_x[j] || a.value[i] != b.value[j]) {
              ++bad;
              ADD_FAILURE() << ctx << ": ray (" << k1 << "," << k2 << ") depth " << a.depth[i]
                            << " hit_x " << a.hit_x[i] << " value " << a.value[i]
                            << " vs canonical ray (" << ck[1] << "," << ck[2] << ") depth "
                            << b.depth[j] << " hit_x " << b.hit_x[j] << " value " << b.value[j];
            }
          }
        }
        if (bad > 0) return;
      }
    }
  }
}

TEST(Mirror48, DistinctMagnitudes) {
  check_all_48({13, 8, 3}, 1);
}
TEST(Mirror48, EvenMajorMagnitude) {
  check_all_48({12, 5, 7}, 2);
}
TEST(Mirror48, LargeMagnitudes) {
  check_all_48({1000003, 524287, 17}, 3);
}
TEST(Mirror48, MinorMagnitudesTied) {
  check_all_48({9, 4, 4}, 4);
}
TEST(Mirror48, MinorEqualsMajorMinusOne) {
  check_all_48({(1 << 20) + 1, 1 << 20, 1}, 5);
}
// One zero component: flipping its axis reverses that k (see the header).
TEST(Mirror48, ZeroMinorComponent) {
  check_all_48({7, 0, 3}, 6);
}
TEST(Mirror48, TwoZeroMinorComponents) {
  check_all_48({5, 0, 0}, 7);
}

// Major tie |d| = (5, 5, 2) at a fixed placement: the 8 sign flips give the canonical image.
TEST(Mirror48, MajorTieSignFlipsAreExact) {
  const Dims cn{9, 8, 6};
  const Volume N = random_volume(cn, 0.08, 8);
  const std::array<std::int64_t, 3> m{5, 5, 2};
  const View canon_view(cn, {5, 5, 2});
  for (bool early : {true, false}) {
    const Frame canon = render(N, canon_view, early);
    for (int signs = 0; signs < 8; ++signs) {
      const Case c = make_case(N, m, 0, signs);
      const View view(c.dims, c.dir);
      ASSERT_EQ(view.major(), 0);
      const Frame got = render(c.volume, view, early);
      const std::string ctx = "magnitudes (5,5,2) volume seed 8 " + case_name(c, 0, signs);
      EXPECT_TRUE(got.rays == canon.rays) << ctx << ": ray image differs";
      EXPECT_TRUE(got.counters == canon.counters) << ctx << ": counters differ";
    }
  }
}

// Full diagonal: every placement and sign gives the same multiset of hits (depth, value).
TEST(Mirror48, FullDiagonalGivesTheSameHitsInAll48Cases) {
  const Dims cn{6, 6, 6};
  for (std::int64_t w : {1, 3, 4}) {
    const Volume N = random_volume(cn, 0.1, 9);
    const std::array<std::int64_t, 3> m{w, w, w};
    auto hits = [](const Frame& f) {
      std::vector<std::pair<std::int32_t, float>> h;
      for (std::size_t i = 0; i < f.rays.depth.size(); ++i) {
        if (f.rays.depth[i] >= 0) h.emplace_back(f.rays.depth[i], f.rays.value[i]);
      }
      std::sort(h.begin(), h.end());
      return h;
    };
    const auto canon = hits(render(N, View(cn, {w, w, w}), true));
    ASSERT_GT(canon.size(), 10u);
    for (int placement = 0; placement < 6; ++placement) {
      for (int signs = 0; signs < 8; ++signs) {
        const Case c = make_case(N, m, placement, signs);
        EXPECT_EQ(hits(render(c.volume, View(c.dims, c.dir), true)), canon)
            << "magnitudes (" << w << "," << w << "," << w << ") volume seed 9 "
            << case_name(c, placement, signs);
      }
    }
  }
}

}  // namespace
}  // namespace drc
