// The geometry between the ray grid and the screen (fr-lines.md §5), in two forms: the reference
// functions of one point (zbuffer_point, ray_coordinates, nearest_ray), and the forms the image
// stages step through a whole frame with: HitPoints (tables over the normalized major coordinate,
// so a z-buffer point or a hit depth costs two subtractions instead of two floor divisions and two
// double divisions) and PixelRayMap (the affine pixel-to-ray map stepped along a screen row, whose
// nearest-ray rounding is nearest_ray's exactly). Both reproduce the reference bit for bit (tested
// in tests/image_stages_test.cpp); only the bilinear weights come from the stepped map as it is.
#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/screen.hpp"
#include "harness/core/view.hpp"

namespace drc {

/// The z-buffer point of ray (k1, k2): the point of the ray's real line (§5) at the depth of its
/// hit voxel (normalized major coordinate hit_x), original frame. Forward differences of these
/// points over the ray grid are forward differences of the discrete z-buffer.
Vec3 zbuffer_point(const View& view, std::int64_t k1, std::int64_t k2, std::int64_t hit_x);

/// Continuous depth (View::continuous_depth) of the point where the real line of FR ray (k1, k2)
/// (fr-lines.md §5, with its offset c / w - 1/2) enters the cube of its voxel at normalized major
/// coordinate hit_x: the latest of its entries into the voxel's three slabs, within half an FR step
/// in front of the voxel's centre plane (ImageEffects::fr_depth = entry).
double fr_entry_depth(const View& view, std::int64_t k1, std::int64_t k2, std::int64_t hit_x);

/// Continuous ray coordinates (k1, k2) of a screen point (original frame): the real line through
/// it along d meets the normalized plane x = 0 at (0, -k1, -k2) (§5).
std::array<double, 2> ray_coordinates(const View& view, const Vec3& p);

/// Nearest FR ray of a screen point given in the original frame (§5).
std::array<std::int64_t, 2> nearest_ray(const View& view, const Vec3& p);

/// zbuffer_point and the hit voxel's continuous depth from tables over the normalized major
/// coordinate x. zbuffer_point's numerator dq + a1 k1 + a2 k2 is N(x) = w x + a1 F1(x) + a2 F2(x)
/// for every ray (q1 + k1 = F1(x)), so s(x) = N(x) w / |d|^2 and a1 s / w, a2 s / w depend on x
/// alone; the point is (s, a1 s / w - k1, a2 s / w - k2), denormalized. That holds bit for bit
/// while every term of the numerator and N w are integers below 2^53 (exact()); beyond (components
/// near the 2^62 set-up limit) point() calls zbuffer_point.
class HitPoints {
 public:
  /// Tables for `view`; storage is kept, and nothing is recomputed for the same dims and direction.
  void reset(const View& view);
  bool exact() const { return exact_; }

  /// zbuffer_point(view, k1, k2, x), bit for bit.
  Vec3 point(std::int64_t k1, std::int64_t k2, std::int64_t x) const {
    if (!exact_) return zbuffer_point(view_, k1, k2, x);
    const auto xi = static_cast<std::size_t>(x);
    const double qn[3] = {s_[xi], t1_[xi] - static_cast<double>(k1),
                          t2_[xi] - static_cast<double>(k2)};
    Vec3 p;
    for (int i = 0; i < 3; ++i) p[axis_[i]] = flip_[i] ? top_[i] - qn[i] : qn[i];
    return p;
  }
  /// The hit voxel of ray (k1, k2) at x in the original frame (view.denormalize(voxel_at)).
  IVec3 voxel(std::int64_t k1, std::int64_t k2, std::int64_t x) const {
    const auto xi = static_cast<std::size_t>(x);
    const std::int64_t q[3] = {x, f1_[xi] - k1, f2_[xi] - k2};
    IVec3 p;
    for (int i = 0; i < 3; ++i) p[axis_[i]] = flip_[i] ? last_[i] - q[i] : q[i];
    return p;
  }
  /// fr_entry_depth of the same ray and voxel (the FR ray's entry into it).
  double entry_depth(std::int64_t k1, std::int64_t k2, std::int64_t x) const {
    return fr_entry_depth(view_, k1, k2, x);
  }
  /// view.continuous_depth of that voxel, bit for bit: the sum, in the original axis order, of
  /// each axis' term (p - centre) spacing u, read from a table per axis.
  double voxel_depth(std::int64_t k1, std::int64_t k2, std::int64_t x) const {
    const auto xi = static_cast<std::size_t>(x);
    const std::int64_t q[3] = {x, f1_[xi] - k1, f2_[xi] - k2};
    return ((term_[0][static_cast<std::size_t>(q[from_[0]])] +
             term_[1][static_cast<std::size_t>(q[from_[1]])]) +
            term_[2][static_cast<std::size_t>(q[from_[2]])]) +
           radius_;
  }
  /// voxel_depth of the rays (k1, k2_first + c), c in [0, n), as floats, from their hit voxels'
  /// hit_x (-1, a miss, gives depth -1); branch-free, so that the row vectorizes.
  void voxel_depth_row(std::int64_t k1, std::int64_t k2_first, std::size_t n,
                       const std::int32_t* hit_x, float* depth) const;

 private:
  View view_{{1, 1, 1}, {1, 0, 0}};
  bool built_ = false, exact_ = false;
  std::vector<double> s_, t1_, t2_;    // s(x), a1 s / w, a2 s / w
  std::vector<std::int64_t> f1_, f2_;  // F1(x), F2(x)
  std::array<int, 3> axis_{};          // original axis of normalized axis i
  std::array<bool, 3> flip_{};         // normalized axis i runs against the original one
  std::array<double, 3> top_{};        // dims - 1 along normalized axis i, as zbuffer_point has it
  std::array<std::int64_t, 3> last_{};
  Vec3 centre_{}, u_{}, spacing_{1, 1, 1};  // u_: the world direction
  double radius_ = 0;
  // Per original axis a: its depth term (p_a - centre_a) spacing_a u_a over the normalized
  // coordinate q of the axis that feeds it (from_[a]: p_a = flip ? last - q : q).
  std::array<std::vector<double>, 3> term_;
  std::array<int, 3> from_{};
};

/// Rays [k1_lo, k1_hi] x [k2_lo, k2_hi] of a ray image (k1_lo > k1_hi or k2_lo > k2_hi: none).
struct RayWindow {
  std::int64_t k1_lo, k1_hi, k2_lo, k2_hi;
};
/// Every ray of `rays`' rectangle.
inline RayWindow whole_window(const RayImage& rays) {
  return {rays.k1_min, rays.k1_min + rays.rows - 1, rays.k2_min, rays.k2_min + rays.cols - 1};
}

/// The pixel-to-ray map of a screen, stepped: ray_coordinates(view, screen.pixel_center(x, y)) is
/// affine in (x, y), k(x, y) = k(0, y) + x dk/dx, evaluated here with one multiply-add per pixel.
/// Its values lie within eps() of the reference's; the nearest rays of a row are the reference's
/// exactly, because a pixel whose stepped coordinate lies within eps() of a rounding boundary
/// (half an integer) is rounded by nearest_ray itself.
class PixelRayMap {
 public:
  PixelRayMap(const View& view, const Screen& screen);

  /// Ray coordinates of pixel (x, y) on the stepped map.
  double k1(int x, int y) const { return (k0_[0] + y * dy_[0]) + x * dx_[0]; }
  double k2(int x, int y) const { return (k0_[1] + y * dy_[1]) + x * dx_[1]; }
  double eps() const { return eps_; }

  /// For pixels [0, width) of row y: the slot in `rays` (r * cols + c) of each pixel's nearest
  /// ray, or -1 outside the ray rectangle. Returns how many pixels needed nearest_ray itself.
  /// 32-bit slots (the warp gathers 16 per instruction): a ray image of 2^31 rays or more, which
  /// no memory budget admits (8 GiB per payload array), is refused with std::length_error.
  /// With AVX-512 a row is mapped 16 pixels at a time in float (the same slots, bit for bit, and
  /// the same count: see float_near_half_).
  int nearest_slots(int y, const RayImage& rays, std::int32_t* slot) const;
  /// nearest_slots for pixels [x0, x1) of row y only (slot[x] for x in that range), and -1 for
  /// the pixels whose nearest ray lies outside `within` (rays of the rectangle).
  int nearest_slots(int y, const RayImage& rays, std::int32_t* slot, int x0, int x1,
                    const RayWindow& within) const;
  /// nearest_slots without the float pass: the stepped map in double for every pixel.
  int nearest_slots_double(int y, const RayImage& rays, std::int32_t* slot) const;

  /// The pixels [x0, x1) of row y outside of which no pixel's nearest ray (nearest_ray's, exact)
  /// lies in `rays`: the row's stepped coordinates kept within one ray of that window (half a
  /// ray for the rounding, eps() for the stepping), widened by a pixel. x0 >= x1 if the row has
  /// none.
  std::pair<int, int> pixels_near(int y, const RayWindow& rays) const;

 private:
  int nearest_slots(int y, const RayImage& rays, std::int32_t* slot, int x0, int x1,
                    const RayWindow& within, bool float_pass) const;

  const View& view_;
  const Screen& screen_;
  double k0_[2]{}, dx_[2]{}, dy_[2]{};
  double eps_ = 0;
  // The float pass: a pixel whose float coordinates lie within 1/2 - float_near_half_ of a half
  // is mapped again in double (float_near_half_ <= 1/2 - eps_ - the float pass's error bound, so
  // every pixel the double map would hand to nearest_ray is among them). 0: no float pass (a
  // screen coarser than 16 voxels per pixel, whose error bound would be too wide).
  float float_near_half_ = 0;
};

}  // namespace drc
