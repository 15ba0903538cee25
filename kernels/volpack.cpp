// volpack — the peer: Lacroute & Levoy's shear-warp renderer (VolPack 1.0b3, Debian's
// libvolpack1), linked dynamically, driven through its public API only.
//
// Computes: the screen of harness/core/screen.hpp (same pixels, same parallel rays along the view's
//   unit direction u) of the volume with binary opacity: opacity 1 where value >= threshold, 0
//   below (voxels of opacity 0 are dropped from VolPack's run-length encoding), early ray
//   termination at pixel opacity 0.95 (VP_MAX_RAY_OPACITY, the value VolPack's manual suggests).
//   A pixel hits where VolPack's final opacity is >= 1/2. Depth comes from VolPack's depth cueing:
//   every object voxel has luminance 1, the fog factor exp(-D) with D = t / (2 r) in [0, 1]
//   (t = View::continuous_depth, r the bounding radius) makes the 8-bit luminance over opacity a
//   coding of the first hit's depth, decoded as t = -2 r ln(L / A). Value: VolPack has no voxel
//   value in its image; the pixel's opacity A / 255 is stored instead.
// How the view is handed over: VolPack maps object coordinates (the volume in a unit cube, voxel
//   i at (i - n/2) / max n) through model, view and projection matrices and a viewport to image
//   coordinates; pixel (x, y) of its image is image point (x, y) (checked with a voxel block,
//   tests/volpack_test.cpp). The model matrix is set to the affine map that sends voxel centre p
//   (original frame) to ((p - o) . e1 / pitch, (p - o) . e2 / pitch) and clip depth (p - c) . u /
//   r, so its pixel (x, y) is the ray of drc's pixel (x, y); view and projection are identities.
// Source: P. Lacroute, M. Levoy, "Fast Volume Rendering Using a Shear-Warp Factorization of the
//   Viewing Transformation", SIGGRAPH 1994; VolPack's manual pages (vpClassifyScanline,
//   vpSetLookupShader, vpSetDepthCueing, vpRenderClassifiedVolume).
// Cost: prepare (timed apart as prepare_s) binarizes the volume one scanline at a time and runs
//   VolPack's classification (three run-length encoded copies, one per principal axis); a frame is
//   one vpRenderClassifiedVolume (shear, composite the runs slice by slice with bilinear
//   resampling, 2D warp) plus an O(pixels) decode. VolPack is single-threaded: the harness hands
//   it the whole screen as one tile (KernelInfo::whole_frame), so threads do not change its time.
// Guarantees: none of the FR kernels' (floating point, resampled, not exactly-once); images agree
//   with fr_ray's to a tolerance (tests/volpack_test.cpp). visits.total is 0: VolPack does not
//   report how many voxels it composites. rays.crossing counts pixels with any opacity.
// Limits: VolPack refuses scanlines longer than VP_MAX_VOLUME_DIM = 1024 and calls exit() when an
//   allocation fails, so prepare refuses, with std::invalid_argument, dims outside [2, 1024] and
//   volumes whose classified copies would not fit in half the memory available now.
// Floating point: VolPack's own floating-point exception flags are its business: they are held
//   (feholdexcept) around each VolPack call and the caller's environment restored after.
#include <fmt/format.h>
#include <unistd.h>
#include <volpack.h>

#include <algorithm>
#include <array>
#include <cfenv>
#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "harness/core/fp_hold.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

constexpr double kMaxRayOpacity = 0.95;  // VP_MAX_RAY_OPACITY: early ray termination
constexpr int kHitAlpha = 128;           // a pixel hits where opacity >= 128 / 255
constexpr double kFogDensity = 1.0;      // exp(-D): the best-resolved depth code in 8 bits

void check_vp(vpContext* vpc, vpResult r, const char* what) {
  if (r != VP_OK) {
    const char* s = vpGetErrorString(r);
    throw std::runtime_error(fmt::format("volpack: {} failed: {}", what, s != nullptr ? s : "?"));
  }
  (void)vpc;
}

// What prepare builds: a VolPack context holding the classified volume. Rendering changes the
// context (matrices, image), so frames take the lock; the harness renders one frame at a time.
struct Prepared {
  vpContext* vpc = nullptr;
  std::array<float, 2> opacity{0.0f, 1.0f};  // classifier table, indexed by the occupancy field
  std::array<float, 2> color{0.0f, 255.0f};  // lookup shader table, same field
  std::vector<float> depth_code;             // (A, L) -> D = -ln(L / A) / density, A >= kHitAlpha
  std::mutex lock;
  std::vector<unsigned char> image;  // VP_LUMINANCEA, 2 bytes per pixel
  int width = 0, height = 0;

  Prepared() = default;
  Prepared(const Prepared&) = delete;
  Prepared& operator=(const Prepared&) = delete;
  ~Prepared() {
    if (vpc != nullptr) {
      FpHold hold;
      vpDestroyContext(vpc);
    }
  }
};

// Bytes VolPack's classified volume may take: per principal axis one copy of every non-transparent
// voxel (2-byte shade field + 1-byte opacity, padded to 4) plus run lengths (2 per run, one run
// boundary per transition along a scanline, at most two per voxel) and per-scanline offsets.
double classified_bytes_bound(std::uint64_t object_voxels, const Dims& n) {
  const double scanlines = static_cast<double>(n[0] * n[1] + n[1] * n[2] + n[0] * n[2]);
  const double runs = 2.0 * static_cast<double>(object_voxels) + 2.0 * scanlines;
  return 3.0 * 4.0 * static_cast<double>(object_voxels) + 2.0 * runs + 8.0 * scanlines;
}

double available_memory_bytes() {
  const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 0.0;
  return static_cast<double>(pages) * static_cast<double>(page);
}

template <class T>
std::uint64_t count_objects(const T* voxels, std::uint64_t count,
                            const ThresholdTest<T>& is_object) {
  std::uint64_t c = 0;
  for (std::uint64_t i = 0; i < count; ++i) c += is_object(voxels[i]) ? 1 : 0;
  return c;
}

std::shared_ptr<const void> prepare(const Volume& volume, const View& view,
                                    const RenderParams& params) {
  if (!view.unit_spacing()) {
    // set_view maps grid coordinates with drc's screen axes; with spacing they are world axes.
    throw std::invalid_argument(
        "volpack: unit voxel spacing only (the view hand-over is in grid units); resample the "
        "volume or use another kernel");
  }
  const Dims& n = volume.dims();
  for (int a = 0; a < 3; ++a) {
    if (n[a] < 2 || n[a] > VP_MAX_VOLUME_DIM) {
      throw std::invalid_argument(fmt::format(
          "volpack: dims {}x{}x{} outside VolPack's range: every dimension must be in [2, {}]",
          n[0], n[1], n[2], VP_MAX_VOLUME_DIM));
    }
  }
  if (params.projection != Projection::first_hit) {
    throw std::invalid_argument("volpack: only the first_hit projection (binary opacity)");
  }
  const std::uint64_t voxels = volume.voxel_count();
  const std::uint64_t objects = with_voxels(volume, [&](const auto* v) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(v)>>;
    return count_objects(v, voxels, ThresholdTest<T>(params.threshold));
  });
  const double need = classified_bytes_bound(objects, n);
  const double have = available_memory_bytes();
  if (need > 0.5 * have) {
    throw std::invalid_argument(fmt::format(
        "volpack: its classified volume may need {:.2f} GiB, more than half of the {:.2f} GiB "
        "available; VolPack exits the process when an allocation fails, so it is not started",
        need / (1 << 30), have / (1 << 30)));
  }

  auto p = std::make_shared<Prepared>();
  FpHold hold;
  p->vpc = vpCreateContext();
  if (p->vpc == nullptr) throw std::runtime_error("volpack: vpCreateContext failed");
  vpContext* vpc = p->vpc;
  // One 2-byte voxel field, 0 or 1: the lookup shader needs a 2-byte colour index, and the same
  // field indexes the opacity table.
  check_vp(
      vpc,
      vpSetVolumeSize(vpc, static_cast<int>(n[0]), static_cast<int>(n[1]), static_cast<int>(n[2])),
      "vpSetVolumeSize");
  check_vp(vpc, vpSetVoxelSize(vpc, 2, 1, 1, 1), "vpSetVoxelSize");
  check_vp(vpc, vpSetVoxelField(vpc, 0, 2, 0, 1), "vpSetVoxelField");
  check_vp(vpc, vpSetClassifierTable(vpc, 0, 0, p->opacity.data(), sizeof(float) * 2),
           "vpSetClassifierTable");
  check_vp(vpc, vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.5), "vpSetd(VP_MIN_VOXEL_OPACITY)");
  check_vp(vpc, vpSetLookupShader(vpc, 1, 1, 0, p->color.data(), sizeof(float) * 2, 0, nullptr, 0),
           "vpSetLookupShader");
  check_vp(vpc, vpSetDepthCueing(vpc, 1.0, kFogDensity), "vpSetDepthCueing");
  check_vp(vpc, vpEnable(vpc, VP_DEPTH_CUE, 1), "vpEnable(VP_DEPTH_CUE)");

  // Classification, one scanline at a time (z-major, then y), so no 3D voxel array is kept.
  // Padded: vpClassifyScanline copies the last voxel with a memcpy a few bytes wider than the
  // 2-byte voxel (ASan saw a 3-byte read at the end of a 7-voxel scanline), so the buffer holds
  // kScanlinePad zero voxels more than the scanline; VolPack reads, never uses, them.
  constexpr std::size_t kScanlinePad = 8;
  std::vector<std::uint16_t> scanline(static_cast<std::size_t>(n[0]) + kScanlinePad, 0);
  with_voxels(volume, [&](const auto* v) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(v)>>;
    const ThresholdTest<T> is_object(params.threshold);
    for (std::int64_t z = 0; z < n[2]; ++z) {
      for (std::int64_t y = 0; y < n[1]; ++y) {
        const T* row = v + volume.index(0, y, z);
        for (std::int64_t x = 0; x < n[0]; ++x)
          scanline[static_cast<std::size_t>(x)] = is_object(row[x]) ? 1 : 0;
        check_vp(vpc, vpClassifyScanline(vpc, scanline.data()), "vpClassifyScanline");
      }
    }
  });

  // Depth decode table: D = -ln(L / A) / density for every (A, L) with A >= kHitAlpha.
  p->depth_code.assign(256 * 256, 0.0f);
  for (int a = kHitAlpha; a < 256; ++a) {
    for (int l = 0; l < 256; ++l) {
      const double t = std::min(1.0, std::max(static_cast<double>(l) / a, 1e-3));
      p->depth_code[static_cast<std::size_t>(a) * 256 + static_cast<std::size_t>(l)] =
          static_cast<float>(-std::log(t) / kFogDensity);
    }
  }
  return p;
}

// The model matrix (object coordinates -> clip coordinates) that puts drc's screen on VolPack's
// image: voxel i of axis a sits at object coordinate (i - n_a / 2) / max n.
void set_view(vpContext* vpc, const View& view, const Screen& s) {
  const Dims& n = view.dims();
  const double maxdim = static_cast<double>(std::max({n[0], n[1], n[2]}));
  const Vec3 c = view.volume_center();
  const double r = view.bounding_radius();
  vpMatrix4 m{};
  const double w = s.width, h = s.height;
  double off_x = 0, off_y = 0, off_z = 0;
  for (int a = 0; a < 3; ++a) {
    const double half = 0.5 * static_cast<double>(n[a]);  // object 0 is voxel coordinate n/2
    m[0][a] = 2.0 * s.e1[a] * maxdim / (s.pitch * w);
    m[1][a] = 2.0 * s.e2[a] * maxdim / (s.pitch * h);
    m[2][a] = s.u[a] * maxdim / r;
    off_x += s.e1[a] * (half - s.origin[a]);
    off_y += s.e2[a] * (half - s.origin[a]);
    off_z += s.u[a] * (half - c[a]);
  }
  m[0][3] = 2.0 * off_x / (s.pitch * w) - 1.0;
  m[1][3] = 2.0 * off_y / (s.pitch * h) - 1.0;
  m[2][3] = off_z / r;  // clip z = (p - c) . u / r: -1 at the near plane, 1 at the far one
  m[3][3] = 1.0;
  check_vp(vpc, vpCurrentMatrix(vpc, VP_VIEW), "vpCurrentMatrix");
  check_vp(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
  check_vp(vpc, vpCurrentMatrix(vpc, VP_PROJECT), "vpCurrentMatrix");
  check_vp(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
  check_vp(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
  check_vp(vpc, vpSetMatrix(vpc, m), "vpSetMatrix");
}

void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  if (in.prepared == nullptr) throw std::logic_error("volpack: run without prepare");
  auto& p = *const_cast<Prepared*>(static_cast<const Prepared*>(in.prepared));
  const Screen& s = in.screen;
  const std::scoped_lock guard(p.lock);
  {
    FpHold hold;
    if (p.width != s.width || p.height != s.height) {
      p.image.assign(static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height) * 2, 0);
      p.width = s.width;
      p.height = s.height;
      check_vp(p.vpc,
               vpSetImage(p.vpc, p.image.data(), s.width, s.height, 2 * s.width, VP_LUMINANCEA),
               "vpSetImage");
    }
    set_view(p.vpc, in.view, s);
    // Visit-all mode: no early ray termination (a pixel's opacity never exceeds 1).
    check_vp(p.vpc,
             vpSetd(p.vpc, VP_MAX_RAY_OPACITY, in.params.early_termination ? kMaxRayOpacity : 1.0),
             "vpSetd(VP_MAX_RAY_OPACITY)");
    check_vp(p.vpc, vpRenderClassifiedVolume(p.vpc), "vpRenderClassifiedVolume");
  }
  // Decode the tile (the whole screen: KernelInfo::whole_frame).
  ScreenImage& image = *out.screen;
  const float depth_scale = static_cast<float>(2.0 * in.view.bounding_radius());
  for (std::int64_t y = tile.r0; y < tile.r1; ++y) {
    for (std::int64_t x = tile.c0; x < tile.c1; ++x) {
      ++counters.rays_rectangle;
      const std::size_t src = 2 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(s.width) +
                                   static_cast<std::size_t>(x));
      const int lum = p.image[src], alpha = p.image[src + 1];
      counters.rays_crossing += alpha > 0 ? 1 : 0;
      if (alpha < kHitAlpha) continue;
      ++counters.rays_hit;
      const std::size_t i = image.at(static_cast<int>(x), static_cast<int>(y));
      image.hit[i] = 1;
      image.depth[i] =
          depth_scale *
          p.depth_code[static_cast<std::size_t>(alpha) * 256 + static_cast<std::size_t>(lum)];
      image.value[i] = static_cast<float>(alpha) / 255.0f;
    }
  }
}

}  // namespace

KernelInfo volpack_kernel() {
  KernelInfo k{
      "volpack",
      "the peer: VolPack's shear-warp (Lacroute-Levoy 1994), binary opacity, early ray termination",
      "Lacroute-Levoy SIGGRAPH 1994; libvolpack (dynamically linked)",
      /*integer_only=*/false,
      /*exactly_once=*/false,
      IndexSpace::pixels,
      /*computes_normals=*/false,
      &run};
  k.prepare = &prepare;
  k.whole_frame = true;
  k.min_dim = 2;
  k.max_dim = VP_MAX_VOLUME_DIM;
  return k;
}

}  // namespace drc
