#include "harness/dist/mpi_render.hpp"

#include <fmt/format.h>
#include <mpi.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "harness/core/fr_walk.hpp"
#include "harness/core/projection.hpp"

namespace drc {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// One ray of a partial ray image: what the first_hit and mip reductions carry (12 bytes).
struct RayRecord {
  std::int32_t depth;  // discrete depth of the ray's voxel, -1: none in this brick
  std::int32_t hit_x;  // its normalized major coordinate
  float value;
};

// Combine by minimal depth: depth strictly increases along a ray and the bricks partition its
// voxels, so the record of least depth is the ray's global first hit. Commutative.
extern "C" void reduce_first_hit(void* in, void* inout, int* len, MPI_Datatype*) {
  const auto* a = static_cast<const RayRecord*>(in);
  auto* b = static_cast<RayRecord*>(inout);
  for (int i = 0; i < *len; ++i) {
    if (a[i].depth >= 0 && (b[i].depth < 0 || a[i].depth < b[i].depth)) b[i] = a[i];
  }
}

// Combine by maximal value, ties by minimal depth: the first occurrence of the ray's maximum, as
// MipRay keeps it walking front to back. Commutative.
extern "C" void reduce_mip(void* in, void* inout, int* len, MPI_Datatype*) {
  const auto* a = static_cast<const RayRecord*>(in);
  auto* b = static_cast<RayRecord*>(inout);
  for (int i = 0; i < *len; ++i) {
    if (a[i].depth < 0) continue;
    if (b[i].depth < 0 || a[i].value > b[i].value ||
        (a[i].value == b[i].value && a[i].depth < b[i].depth)) {
      b[i] = a[i];
    }
  }
}

MPI_Datatype record_type() {
  static MPI_Datatype type = [] {
    int lengths[3] = {1, 1, 1};
    MPI_Aint offsets[3] = {offsetof(RayRecord, depth), offsetof(RayRecord, hit_x),
                           offsetof(RayRecord, value)};
    MPI_Datatype types[3] = {MPI_INT32_T, MPI_INT32_T, MPI_FLOAT};
    MPI_Datatype t, resized;
    MPI_Type_create_struct(3, lengths, offsets, types, &t);
    MPI_Type_create_resized(t, 0, sizeof(RayRecord), &resized);
    MPI_Type_commit(&resized);
    MPI_Type_free(&t);
    return resized;
  }();
  return type;
}

// Every rank runs f; if any rank threw, every rank throws the message of the lowest failing rank.
template <class F>
void on_all_ranks(const MpiSession& s, F&& f) {
  std::string error;
  try {
    f();
  } catch (const std::exception& e) {
    error = e.what();
    if (error.empty()) error = "unknown error";
  }
  const int mine = error.empty() ? s.size() : s.rank();
  int first = s.size();
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first == s.size()) return;
  int length = static_cast<int>(error.size());
  MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
  error.resize(static_cast<std::size_t>(length));
  MPI_Bcast(error.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
  throw std::runtime_error(error);
}

struct Slab {
  std::int64_t z0 = 0, z1 = 0;  // original z in [z0, z1)
};

Slab slab_of(const Dims& n, int rank, int ranks) {
  return {n[2] * rank / ranks, n[2] * (rank + 1) / ranks};
}

// The part of a ray's span whose voxels lie in the slab: the original z is monotonic along every
// ray, so it is one run of x, cut by the same ceil/floor arithmetic as View::ray_span.
RaySpan clip_to_slab(const View& view, std::int64_t k1, std::int64_t k2, RaySpan span,
                     const Slab& slab) {
  const int i = view.axes()[0] == 2 ? 0 : (view.axes()[1] == 2 ? 1 : 2);
  const std::int64_t n2 = view.dims()[2];
  const std::int64_t lo = view.signs()[2] > 0 ? slab.z0 : n2 - slab.z1;
  const std::int64_t hi = view.signs()[2] > 0 ? slab.z1 - 1 : n2 - 1 - slab.z0;
  if (i == 0) {
    span.entry = std::max(span.entry, lo);
    span.exit = std::min(span.exit, hi);
    return span;
  }
  const std::int64_t a = i == 1 ? view.a1() : view.a2(), k = i == 1 ? k1 : k2;
  const XInterval in_slab = fr_x_interval(a, view.c(), view.w(), k + lo, k + hi, view.X());
  span.entry = std::max(span.entry, in_slab.first);
  span.exit = std::min(span.exit, in_slab.last);
  return span.empty() ? RaySpan{0, -1} : span;
}

// The slab of a raw file, read alone: dims and type from the options or the Open SciVis name.
Volume read_raw_slab(const VolumeSource& src, const Dims& n, DType t, const Slab& slab) {
  const std::uint64_t plane =
      static_cast<std::uint64_t>(n[0]) * static_cast<std::uint64_t>(n[1]) * dtype_size(t);
  std::ifstream in(src.file, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error(fmt::format("cannot open volume file '{}'", src.file));
  const auto size = static_cast<std::uint64_t>(in.tellg());
  if (size != plane * static_cast<std::uint64_t>(n[2])) {
    throw std::runtime_error(fmt::format("'{}' has {} bytes, expected {}x{}x{} {} = {} bytes",
                                         src.file, size, n[0], n[1], n[2], dtype_name(t),
                                         plane * static_cast<std::uint64_t>(n[2])));
  }
  Volume v({n[0], n[1], std::max<std::int64_t>(1, slab.z1 - slab.z0)}, t, src.max_bytes);
  in.seekg(static_cast<std::streamoff>(plane * static_cast<std::uint64_t>(slab.z0)));
  in.read(static_cast<char*>(v.raw_bytes()),
          static_cast<std::streamsize>(plane * static_cast<std::uint64_t>(slab.z1 - slab.z0)));
  if (!in) throw std::runtime_error(fmt::format("cannot read '{}'", src.file));
  return v;
}

struct Brick {
  Dims dims{};  // the global volume's
  DType dtype = DType::u8;
  Slab slab;
  Volume voxels;  // dims (n0, n1, z1 - z0): the slab, x fastest, so local = global - z0 n0 n1
  std::int64_t offset = 0;
  double max_value = 0;
};

Brick load_brick(const VolumeSource& src, const MpiSession& s) {
  Brick b;
  const bool raw =
      !src.file.empty() && !src.resample &&
      detect_format(src.file, src.format, src.dims[0] > 0 || src.dtype.has_value()) == "raw";
  if (raw) {
    Dims n = src.dims;
    std::optional<DType> t = src.dtype;
    const RawSpec spec = parse_raw_name(src.file);
    if (n[0] <= 0 && spec.found) n = spec.dims;
    if (!t && spec.found) t = spec.dtype;
    if (n[0] <= 0 || !t) {
      throw std::invalid_argument(fmt::format(
          "raw volume '{}': give --dims and --dtype (or an Open SciVis name)", src.file));
    }
    b.dims = n;
    b.dtype = *t;
    if (s.size() > n[2])
      throw std::invalid_argument(
          fmt::format("{} ranks for {} z slices: at most one rank per slice", s.size(), n[2]));
    b.slab = slab_of(n, s.rank(), s.size());
    b.voxels = read_raw_slab(src, n, *t, b.slab);
  } else {
    // Made whole by this rank, then cropped: peak memory is the whole volume (generators and
    // parsed formats have no slab entry point yet).
    const LoadedVolume whole = load_volume(src);
    const Vec3 sp = whole.render_spacing();
    if (!(sp[0] == 1 && sp[1] == 1 && sp[2] == 1)) {
      throw std::invalid_argument(
          "mpirun drc render renders in voxel units only: this volume has a voxel spacing "
          "(render it without mpirun, or resample it)");
    }
    b.dims = whole.volume.dims();
    b.dtype = whole.volume.dtype();
    if (s.size() > b.dims[2]) {
      throw std::invalid_argument(
          fmt::format("{} ranks for {} z slices: at most one rank per slice", s.size(), b.dims[2]));
    }
    b.slab = slab_of(b.dims, s.rank(), s.size());
    const std::size_t plane = static_cast<std::size_t>(b.dims[0] * b.dims[1]) * dtype_size(b.dtype);
    b.voxels = Volume({b.dims[0], b.dims[1], b.slab.z1 - b.slab.z0}, b.dtype);
    std::memcpy(b.voxels.raw_bytes(),
                static_cast<const char*>(whole.volume.raw_bytes()) +
                    plane * static_cast<std::size_t>(b.slab.z0),
                plane * static_cast<std::size_t>(b.slab.z1 - b.slab.z0));
  }
  b.offset = b.slab.z0 * b.dims[0] * b.dims[1];
  b.max_value = b.voxels.range().second;
  return b;
}

struct BrickCounts {
  std::uint64_t visits = 0;  // voxel tests this rank made
};

// The global rays through the brick, into a partial ray image over the global rectangle.
template <class T, bool Verify>
void cast_brick_typed(const Brick& b, const View& view, const RenderParams& p, const T* voxels,
                      RayImage& image, VisitCounts* visits, BrickCounts& counts) {
  const ThresholdTest<T> is_object(p.threshold);
  const ProjectionSetup setup(view, p);
  const std::int64_t w = view.w(), a1 = view.a1(), a2 = view.a2(), c = view.c();
  std::vector<std::uint64_t> row_visits(static_cast<std::size_t>(view.k1_count()), 0);
  tbb::parallel_for(view.k1_min(), view.k1_max() + 1, [&](std::int64_t k1) {
    std::uint64_t tests = 0;
    for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
      const RaySpan span = clip_to_slab(view, k1, k2, view.ray_span(k1, k2), b.slab);
      if (span.empty()) continue;
      FrWalker walk(view, k1, k2, span.entry);
      const std::size_t slot = image.at(k1, k2);
      auto voxel = [&]() -> T {
        ++tests;
        const auto local = static_cast<std::size_t>(walk.index - b.offset);
        if constexpr (Verify) visits->add(local);
        return voxels[local];
      };
      if (p.projection == Projection::first_hit) {
        for (;;) {
          const T v = voxel();
          if (is_object(v)) {
            image.depth[slot] = static_cast<std::int32_t>(walk.depth(c));
            image.hit_x[slot] = static_cast<std::int32_t>(walk.x);
            image.value[slot] = static_cast<float>(v);
            if (p.early_termination) break;
            // visit-all: keep walking, the first hit stays
            while (walk.x != span.exit) {
              walk.step();
              (void)voxel();
            }
            break;
          }
          if (walk.x == span.exit) break;
          walk.step();
        }
        continue;
      }
      auto project = [&](auto acc) {
        std::int64_t numerator = w * walk.x + a1 * walk.y + a2 * walk.z + c;
        for (;;) {
          acc.add(voxel(), numerator, walk.x, setup);
          if (walk.x == span.exit) break;
          const std::int64_t y = walk.y, z = walk.z;
          walk.step();
          numerator += w + a1 * (walk.y - y) + a2 * (walk.z - z);
        }
        acc.store(image, slot, setup);
      };
      if (p.projection == Projection::mip) {
        project(MipRay<T>{});
      } else if (exact_xray<T>(p)) {
        project(XrayRay<T, true>{});
      } else {
        project(XrayRay<T, false>{});
      }
    }
    row_visits[static_cast<std::size_t>(k1 - view.k1_min())] = tests;
  });
  counts = {};
  for (std::uint64_t v : row_visits) counts.visits += v;
}

void cast_brick(const Brick& b, const View& view, const RenderParams& p, RayImage& image,
                VisitCounts* visits, BrickCounts& counts) {
  with_voxels(b.voxels, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    if (visits != nullptr) {
      cast_brick_typed<T, true>(b, view, p, voxels, image, visits, counts);
    } else {
      cast_brick_typed<T, false>(b, view, p, voxels, image, visits, counts);
    }
  });
}

// Reduces the partial ray images onto rank 0. Returns the bytes this rank passed to MPI.
std::uint64_t combine(RayImage& image, Projection p, std::vector<RayRecord>& records,
                      const MpiSession& s) {
  const auto n = static_cast<int>(image.depth.size());
  if (p == Projection::xray) {
    if (!image.sum.empty()) {
      std::vector<std::int64_t> out(s.rank() == 0 ? image.sum.size() : 0);
      MPI_Reduce(image.sum.data(), out.data(), n, MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
      if (s.rank() == 0) image.sum = std::move(out);
      return image.sum.size() * sizeof(std::int64_t);
    }
    std::vector<double> out(s.rank() == 0 ? image.accum.size() : 0);
    MPI_Reduce(image.accum.data(), out.data(), n, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    if (s.rank() == 0) image.accum = std::move(out);
    return image.accum.size() * sizeof(double);
  }
  records.resize(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < records.size(); ++i)
    records[i] = {image.depth[i], image.hit_x[i], image.value[i]};
  std::vector<RayRecord> out(s.rank() == 0 ? records.size() : 0);
  MPI_Op op;
  MPI_Op_create(p == Projection::mip ? &reduce_mip : &reduce_first_hit, /*commute=*/1, &op);
  MPI_Reduce(records.data(), out.data(), n, record_type(), op, 0, MPI_COMM_WORLD);
  MPI_Op_free(&op);
  if (s.rank() == 0) {
    for (std::size_t i = 0; i < out.size(); ++i) {
      image.depth[i] = out[i].depth;
      image.hit_x[i] = out[i].hit_x;
      image.value[i] = out[i].value;
    }
  }
  return records.size() * sizeof(RayRecord);
}

// The counters of fr-lines §6 for the combined image, as fr_ray counts them in one process:
// rays of the rectangle, rays whose global span is non-empty, rays that hit (the accumulator's
// hit()), and the voxel tests of the single-process caster (in front of and including each hit
// with early termination, the whole span otherwise).
Counters global_counters(const View& view, const RayImage& image, const RenderParams& p) {
  Counters c;
  for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
    for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
      ++c.rays_rectangle;
      const RaySpan span = view.ray_span(k1, k2);
      if (span.empty()) continue;
      ++c.rays_crossing;
      const std::size_t i = image.at(k1, k2);
      const bool hit = projected_hit(image, i);
      c.rays_hit += hit ? 1 : 0;
      const bool stops = p.projection == Projection::first_hit && p.early_termination && hit;
      c.voxels_tested +=
          static_cast<std::uint64_t>(stops ? image.hit_x[i] - span.entry + 1 : span.length());
    }
  }
  return c;
}

// The brick's reference first-hit records by a full scan of its voxels, each assigned to its ray
// arithmetically (independent of the walk): the minimal naive depth per ray.
std::vector<RayRecord> reference_records(const Brick& b, const View& view, double threshold) {
  std::vector<RayRecord> ref(static_cast<std::size_t>(view.ray_count()), RayRecord{-1, -1, 0.0f});
  with_voxels(b.voxels, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    const ThresholdTest<T> is_object(threshold);
    std::size_t i = 0;
    for (std::int64_t z = b.slab.z0; z < b.slab.z1; ++z) {
      for (std::int64_t y = 0; y < b.dims[1]; ++y) {
        for (std::int64_t x = 0; x < b.dims[0]; ++x, ++i) {
          if (!is_object(voxels[i])) continue;
          const IVec3 q = view.normalize({x, y, z});
          const auto [k1, k2] = view.ray_of(q);
          const std::int64_t d = view.naive_depth(q);
          RayRecord& r = ref[static_cast<std::size_t>((k1 - view.k1_min()) * view.k2_count() +
                                                      (k2 - view.k2_min()))];
          if (r.depth < 0 || d < r.depth)
            r = {static_cast<std::int32_t>(d), static_cast<std::int32_t>(q[0]),
                 static_cast<float>(voxels[i])};
        }
      }
    }
  });
  return ref;
}

}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

MpiSession::MpiSession() {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  MPI_Finalize();
}

// What MPI rendering refuses, on every rank alike (before any brick is read).
const KernelInfo& check_job(const MpiRenderJob& job, const RenderParams& params) {
  const KernelInfo* kernel = &find_kernel(job.kernel);
  if (!kernel->mpi_bricks) {
    throw std::invalid_argument(
        fmt::format("under mpirun drc render casts {}'s rays through each rank's brick; "
                    "--kernel {} runs in one process only",
                    default_kernel().name, kernel->name));
  }
  if (params.projection == Projection::composite) {
    throw std::invalid_argument(
        "under mpirun the projections are first_hit, mip and xray (composite needs an ordered "
        "blend of the bricks)");
  }
  if (job.effects.normals == NormalMode::gradient && params.projection == Projection::first_hit) {
    throw std::invalid_argument(
        "under mpirun --normals gradient is not available (rank 0 holds no voxels): use forward "
        "or central");
  }
  check_kernel_projection(*kernel, params);
  return *kernel;
}

// --verify across the bricks: visits per voxel of each brick summed into one global histogram
// (the bricks partition the voxels), the combined image against the bricks' full-scan references
// combined the same way, and xray's mass. Collective; rank 0 fills result's verdict.
void verify_bricks(const MpiSession& s, const Brick& brick, const View& v,
                   const RenderParams& params, const RayImage& image, MpiRenderResult& result) {
  const View* view = &v;
  VisitCounts visits(brick.voxels.voxel_count());
  RayImage checked;
  checked.reset(*view, static_cast<int>(params.projection), !image.sum.empty());
  BrickCounts verify_counts;
  cast_brick(brick, *view, params, checked, &visits, verify_counts);
  std::uint64_t hist[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < visits.size(); ++i) ++hist[std::min<std::uint16_t>(visits[i], 3)];
  MPI_Reduce(s.rank() == 0 ? MPI_IN_PLACE : hist, hist, 4, MPI_UINT64_T, MPI_SUM, 0,
             MPI_COMM_WORLD);
  std::vector<RayRecord> ref = reference_records(brick, *view, params.threshold);
  std::vector<RayRecord> ref_all(s.rank() == 0 ? ref.size() : 0);
  MPI_Op op;
  MPI_Op_create(&reduce_first_hit, 1, &op);
  MPI_Reduce(ref.data(), ref_all.data(), static_cast<int>(ref.size()), record_type(), op, 0,
             MPI_COMM_WORLD);
  MPI_Op_free(&op);
  double mass = 0;  // the volume's sum, for xray: the rays tile the volume
  with_voxels(brick.voxels, [&](const auto* v) {
    for (std::uint64_t i = 0; i < brick.voxels.voxel_count(); ++i)
      mass += static_cast<double>(v[i]);
  });
  MPI_Reduce(s.rank() == 0 ? MPI_IN_PLACE : &mass, &mass, 1, MPI_DOUBLE, MPI_SUM, 0,
             MPI_COMM_WORLD);
  if (s.rank() == 0) {
    const std::uint64_t voxels =
        static_cast<std::uint64_t>(brick.dims[0] * brick.dims[1] * brick.dims[2]);
    nlohmann::json& v = result.verification;
    v["histogram"] = {{"0", hist[0]}, {"1", hist[1]}, {"2", hist[2]}, {"3+", hist[3]}};
    v["no_repeats"] = hist[2] == 0 && hist[3] == 0;
    const bool all = params.projection != Projection::first_hit || !params.early_termination;
    if (all) {
      // fr_ray on the bricks proves nothing empty: the covered set is the tested voxels.
      v["histogram_of"] = "tests";
      v["tested_exactly_once"] = hist[1] == voxels && hist[0] == 0 && hist[2] == 0 && hist[3] == 0;
      if (!v["tested_exactly_once"].get<bool>())
        result.first_bad = fmt::format(
            "not every voxel visited exactly once across {} ranks: histogram 0:{} 1:{} 2:{} "
            "3+:{}",
            s.size(), hist[0], hist[1], hist[2], hist[3]);
    } else if (!v["no_repeats"].get<bool>()) {
      result.first_bad = fmt::format("voxels visited more than once across {} ranks: 2:{} 3+:{}",
                                     s.size(), hist[2], hist[3]);
    }
    if (params.projection == Projection::first_hit) {
      bool same = true;
      for (std::size_t i = 0; i < ref_all.size() && same; ++i) {
        same = ref_all[i].depth == image.depth[i] &&
               (ref_all[i].depth < 0 ||
                (ref_all[i].hit_x == image.hit_x[i] && ref_all[i].value == image.value[i]));
        if (!same && result.first_bad.empty()) {
          const auto k1 = view->k1_min() + static_cast<std::int64_t>(i) / view->k2_count();
          const auto k2 = view->k2_min() + static_cast<std::int64_t>(i) % view->k2_count();
          result.first_bad = fmt::format(
              "fr_ray under MPI ({} ranks) {}: ray ({},{}) depth {} but the full-scan reference "
              "has {}",
              s.size(), view->describe(), k1, k2, image.depth[i], ref_all[i].depth);
        }
      }
      v["ray_image_exact"] = same;
    }
    if (params.projection == Projection::xray && params.attenuation == 0.0) {
      double total = 0;
      for (std::size_t i = 0; i < image.depth.size(); ++i)
        total += image.sum.empty() ? image.accum[i] : static_cast<double>(image.sum[i]);
      v["mass_exact"] = std::fabs(total - mass) <= 1e-9 * std::max(1.0, std::fabs(mass));
      if (!v["mass_exact"].get<bool>() && result.first_bad.empty()) {
        result.first_bad = fmt::format(
            "xray under MPI: the ray sums add up to {} but the volume's voxels to {}", total, mass);
      }
    }
    v["checks"] =
        "visit histograms of every brick summed (bricks partition the voxels); first_hit: "
        "combined ray image == combined full-scan references of the bricks; xray: sum of ray "
        "sums == sum of voxels";
    result.verified = result.first_bad.empty();
    v["verified"] = result.verified;
  }
}

// Rank 0's record of the run: ranks, slabs, the bytes the reduction moved, per-phase seconds.
struct PhaseFigures {
  std::uint64_t bytes_sum, tested;
  double cast_max, reduce_max, finish_s;
};
nlohmann::json mpi_figures(const MpiSession& s, const Brick& brick, const View& v,
                           const RenderParams& params, const RayImage& image,
                           const std::vector<std::int64_t>& slabs, const PhaseFigures& f,
                           std::uint64_t voxels_tested) {
  const View* view = &v;
  const auto [bytes_sum, tested, cast_max, reduce_max, finish_s] = f;
  const std::uint64_t record = params.projection == Projection::xray
                                   ? (image.sum.empty() ? sizeof(double) : sizeof(std::int64_t))
                                   : sizeof(RayRecord);
  const std::uint64_t image_bytes = static_cast<std::uint64_t>(view->ray_count()) * record;
  nlohmann::json slab_list = nlohmann::json::array();
  for (int r = 0; r < s.size(); ++r)
    slab_list.push_back(
        {slabs[2 * static_cast<std::size_t>(r)], slabs[2 * static_cast<std::size_t>(r) + 1]});
  const std::uint64_t plane =
      static_cast<std::uint64_t>(brick.dims[0] * brick.dims[1]) * dtype_size(brick.dtype);
  int levels = 0;
  while ((1 << levels) < s.size()) ++levels;
  return {
      {"ranks", s.size()},
      {"decomposition",
       "slabs along original z, rank r owns [floor(r n2 / P), floor((r+1) n2 / P))"},
      {"slabs_z", slab_list},
      {"brick_bytes_max",
       plane * static_cast<std::uint64_t>((brick.dims[2] + s.size() - 1) / s.size())},
      {"record_bytes", record},
      {"ray_image_bytes", image_bytes},
      {"bytes_passed_to_reduce", bytes_sum},
      {"tree_levels", levels},
      {"bytes_per_frame_tree_model", image_bytes * static_cast<std::uint64_t>(levels)},
      {"voxels_tested", tested},
      {"voxels_tested_behind_hits", tested - voxels_tested},
      {"cast_s_max", cast_max},
      {"reduce_s_max", reduce_max},
      {"finish_s", finish_s},
      {"reduce", params.projection == Projection::xray
                     ? "MPI_SUM"
                     : (params.projection == Projection::mip ? "max value, ties min depth (user op)"
                                                             : "min depth (user op)")}};
}

MpiRenderResult mpi_render(const MpiSession& s, const MpiRenderJob& job) {
  MpiRenderResult result;
  result.root = s.rank() == 0;
  RenderParams params = job.params;
  const KernelInfo* kernel = nullptr;
  on_all_ranks(s, [&] { kernel = &check_job(job, params); });
  Brick brick;
  double load_s = 0;
  on_all_ranks(s, [&] {
    const auto t0 = Clock::now();
    brick = load_brick(job.source, s);
    load_s = seconds_since(t0);
  });
  std::optional<View> view;
  Screen screen;
  RayImage image;
  on_all_ranks(s, [&] {
    view.emplace(brick.dims, job.direction);
    screen = make_screen(*view, job.screen_size, job.up);
    const bool exact = params.projection == Projection::xray && brick.dtype != DType::f32 &&
                       params.attenuation == 0.0;
    image.reset(*view, static_cast<int>(params.projection), exact);
    if (job.repeat < 1) throw std::invalid_argument("--repeat must be >= 1");
  });
  MPI_Reduce(s.rank() == 0 ? MPI_IN_PLACE : &load_s, &load_s, 1, MPI_DOUBLE, MPI_MAX, 0,
             MPI_COMM_WORLD);

  const Volume no_voxels;  // rank 0's image stages read no voxels (gradient normals refused)
  const KernelInput in{no_voxels, *view, screen, params, nullptr};
  std::vector<RayRecord> records;
  BrickCounts counts;
  double cast_s = 0, reduce_s = 0, finish_s = 0;
  std::uint64_t bytes = 0;
  auto one_frame = [&]() {
    MPI_Barrier(MPI_COMM_WORLD);
    const auto t0 = Clock::now();
    const bool exact = !image.sum.empty();
    image.reset(*view, static_cast<int>(params.projection), exact);
    cast_brick(brick, *view, params, image, nullptr, counts);
    cast_s = seconds_since(t0);
    const auto t1 = Clock::now();
    bytes = combine(image, params.projection, records, s);
    reduce_s = seconds_since(t1);
    if (s.rank() == 0) {
      const auto t2 = Clock::now();
      result.frame.rays = image;
      result.frame.screen.reset(screen.width, screen.height);
      finish_screen(*kernel, in, result.frame, job.effects, &result.stages);
      finish_s = seconds_since(t2);
    }
    return seconds_since(t0);
  };
  result.first_frame_s = one_frame();
  for (int i = 0; i < job.repeat; ++i) result.frame_s.push_back(one_frame());

  // Per-rank figures: the slowest cast, the visits every rank made, the bytes reduced.
  double cast_max = cast_s, reduce_max = reduce_s;
  std::uint64_t tested = counts.visits, bytes_sum = bytes;
  MPI_Reduce(s.rank() == 0 ? MPI_IN_PLACE : &cast_max, &cast_max, 1, MPI_DOUBLE, MPI_MAX, 0,
             MPI_COMM_WORLD);
  MPI_Reduce(s.rank() == 0 ? MPI_IN_PLACE : &reduce_max, &reduce_max, 1, MPI_DOUBLE, MPI_MAX, 0,
             MPI_COMM_WORLD);
  MPI_Reduce(s.rank() == 0 ? MPI_IN_PLACE : &tested, &tested, 1, MPI_UINT64_T, MPI_SUM, 0,
             MPI_COMM_WORLD);
  MPI_Reduce(s.rank() == 0 ? MPI_IN_PLACE : &bytes_sum, &bytes_sum, 1, MPI_UINT64_T, MPI_SUM, 0,
             MPI_COMM_WORLD);
  std::vector<std::int64_t> slabs(2 * static_cast<std::size_t>(s.size()));
  const std::int64_t mine[2] = {brick.slab.z0, brick.slab.z1};
  MPI_Gather(mine, 2, MPI_INT64_T, slabs.data(), 2, MPI_INT64_T, 0, MPI_COMM_WORLD);

  if (job.verify) verify_bricks(s, brick, *view, params, image, result);

  if (s.rank() != 0) return result;
  result.dims = brick.dims;
  result.dtype = brick.dtype;
  result.load_s = load_s;
  result.screen = screen;
  result.frame.counters = global_counters(*view, result.frame.rays, params);
  result.mpi = mpi_figures(s, brick, *view, params, image, slabs,
                           {bytes_sum, tested, cast_max, reduce_max, finish_s},
                           result.frame.counters.voxels_tested);
  return result;
}

}  // namespace drc
