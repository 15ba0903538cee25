// drc render: one view of one volume through one kernel, with images, JSON and verification.
#include "harness/render/render.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "harness/core/fr_walk.hpp"
#include "harness/experiment/render_job.hpp"
#include "harness/io/camera_file.hpp"
#include "harness/io/image_files.hpp"
#include "harness/io/image_io.hpp"
#include "tools/cli/commands.hpp"
#include "tools/cli/options.hpp"
#ifdef DRC_MPI
#include "tools/cli/render_mpi.hpp"  // mpirun -np P drc render (sort-last, DRC_MPI builds)
#endif

namespace drc::cli {

namespace {

struct RenderCommand {
  RenderOptions opt;
  std::string out, json, ray_image, depth, ray, save_camera;
  int repeat = 1;
  bool verify = false;
};

void print_ray(const View& view, const Volume& volume, const std::string& spec) {
  const auto comma = spec.find(',');
  if (comma == std::string::npos) {
    throw std::invalid_argument(fmt::format("bad --ray '{}': expected K1,K2", spec));
  }
  constexpr std::int64_t kBig = std::int64_t{1} << 62;
  const std::int64_t k1 = parse_integer(spec.substr(0, comma), "--ray K1", -kBig, kBig);
  const std::int64_t k2 = parse_integer(spec.substr(comma + 1), "--ray K2", -kBig, kBig);
  fmt::print("{}\n", view.describe());
  if (k1 < view.k1_min() || k1 > view.k1_max() || k2 < view.k2_min() || k2 > view.k2_max()) {
    throw std::invalid_argument(
        fmt::format("ray ({},{}) is outside the rectangle k1 [{}, {}] k2 [{}, {}]", k1, k2,
                    view.k1_min(), view.k1_max(), view.k2_min(), view.k2_max()));
  }
  const RaySpan span = view.ray_span(k1, k2);
  if (span.empty()) {
    fmt::print("ray ({},{}) misses the volume\n", k1, k2);
    return;
  }
  fmt::print("ray ({},{}) entry x={} exit x={} ({} voxels)\n", k1, k2, span.entry, span.exit,
             span.length());
  fmt::print("{:>6} {:>6} {:>6} {:>6} {:>10} {:>10}   {:>18} {:>8} {:>7}\n", "x", "y", "z", "",
             "r1", "r2", "voxel (original)", "value", "depth");
  FrWalker walk(view, k1, k2, span.entry);
  for (;;) {
    const IVec3 p = view.denormalize({walk.x, walk.y, walk.z});
    fmt::print("{:>6} {:>6} {:>6} {:>6} {:>10} {:>10}   {:>18} {:>8} {:>7}\n", walk.x, walk.y,
               walk.z, "", walk.r1, walk.r2, fmt::format("({},{},{})", p[0], p[1], p[2]),
               volume.value(p), walk.depth(view.c()));
    if (walk.x == span.exit) break;
    walk.step();
  }
}

void run(RenderCommand& c) {
#ifdef DRC_MPI
  if (render_under_mpi())
    return render_mpi(c.opt, {c.out, c.json, c.ray_image, c.depth, c.ray, c.repeat, c.verify});
#endif
  using Clock = std::chrono::steady_clock;
  // Everything that can be refused is checked before any output is written.
  const KernelInfo& kernel = find_kernel(c.opt.kernel);
  RenderParams params = c.opt.params();

  const ParallelOptions parallel = c.opt.parallel();
  const ImageEffects effects = c.opt.effects();
  if (c.opt.camera_file.empty()) {
    // Refused before loading when malformed; mapped through the spacing below.
    if (c.opt.eye.empty()) c.opt.direction();
    c.opt.up_vector();
    int w = 0, h = 0;
    c.opt.screen_size(w, h);
  }
  if (c.repeat < 1) throw std::invalid_argument("--repeat must be >= 1");
  if (c.out.empty() && c.json.empty() && c.ray_image.empty() && c.depth.empty() && c.ray.empty() &&
      c.save_camera.empty() && !c.verify) {
    throw std::invalid_argument(
        "nothing to do: give --out, --json, --ray-image, --depth, --ray or --verify");
  }
  check_outputs({c.out, c.depth, c.ray_image, c.json, c.save_camera});  // before any work
  // Output formats from the extensions, refused before any work.
  const ImageFormat out_format =
      c.out.empty() ? ImageFormat::png : image_format_for(c.out, "--out");
  const ImageFormat depth_format =
      c.depth.empty() ? ImageFormat::pfm : image_format_for(c.depth, "--depth");
  const ImageFormat ray_format =
      c.ray_image.empty() ? ImageFormat::pfm : image_format_for(c.ray_image, "--ray-image");
  if (!c.ray_image.empty() && kernel.space != IndexSpace::rays) {
    throw std::invalid_argument(
        fmt::format("--ray-image needs a ray-space kernel; {} renders pixels", kernel.name));
  }
  if (!c.ray.empty() &&
      !(c.out.empty() && c.json.empty() && c.ray_image.empty() && c.depth.empty())) {
    throw std::invalid_argument(
        "--ray prints one ray and writes no file: leave out --out, --json, --ray-image, --depth");
  }
  const auto t_load = Clock::now();
  const LoadedVolume loaded = load_volume(c.opt.volume_source());
  const double load_s = std::chrono::duration<double>(Clock::now() - t_load).count();
  const Volume& volume = loaded.volume;
  c.opt.resolve_transfer(params, volume);
  complete_params(params, volume);
  check_kernel_projection(kernel, params);  // before any work or output
  const Vec3 spacing = loaded.render_spacing();
  Camera camera = c.opt.camera(volume, spacing, params.threshold);
  const IVec3 dir = camera.direction;
  const View view(volume.dims(), dir, spacing);
  if (!c.ray.empty()) {
    print_ray(view, volume, c.ray);
    return;
  }
  RenderRequest req;
  req.kernel = &kernel;
  req.params = params;
  req.parallel = parallel;
  req.effects = effects;
  req.direction = dir;
  req.spacing = spacing;
  req.up = camera.up;
  req.frame = camera.frame;
  req.supersample = camera.supersample;
  req.threads = c.opt.threads;
  req.repeat = c.repeat;
  req.verify = c.verify;
  req.facts = c.opt.frame_facts(kernel, volume.dims(), volume.dtype());
  req.facts.load_s = load_s;
  req.facts.spacing = loaded.spacing;
  req.facts.spacing_applied = loaded.spacing_applies;
  req.facts.spacing_unit = loaded.spacing_unit;
  const RenderOutcome job = run_render_job(volume, req);
  camera.frame.width = job.screen.width;  // the camera file names the size it produced
  camera.frame.height = job.screen.height;
  nlohmann::json rec = job.record;
  rec["camera"] = camera_json(camera);
  const Frame& frame = job.frame;
  const ScreenImage& shown = job.shown;
  for (const std::string& failure : job.failures) {
    std::fprintf(stderr, "drc: verification failed: %s\n", failure.c_str());
  }
  const bool failed = !job.failures.empty();

  OutputSet outputs;  // all or none
  if (!c.out.empty()) {
    const bool composite = params.projection == Projection::composite;
    outputs.add(c.out,
                out_format == ImageFormat::png
                    ? encode_png(with_background(projection_image(shown), shown, camera.background,
                                                 composite))
                    : encode_screen_image(out_format, projection_image(shown), shown, composite));
  }
  if (!c.depth.empty()) {
    outputs.add(c.depth,
                encode_scalar_image(depth_format, {shown.width, shown.height, shown.depth, -1.0f}));
  }
  if (!c.ray_image.empty()) {
    outputs.add(
        c.ray_image,
        encode_scalar_image(ray_format,
                            {static_cast<int>(frame.rays.cols), static_cast<int>(frame.rays.rows),
                             ray_projection_values(frame.rays, params.projection), -1.0f}));
  }
  if (!c.json.empty()) outputs.add(c.json, rec.dump(2) + "\n");
  if (!c.save_camera.empty()) outputs.add(c.save_camera, camera_json(camera).dump(2) + "\n");
  outputs.commit();
  std::fprintf(
      stderr,
      "%s: %s median %.3f ms, rays hit %llu of %llu, voxels tested %llu, proven empty %llu\n",
      kernel.name.c_str(), view.describe().c_str(), 1e3 * job.median_s,
      static_cast<unsigned long long>(frame.counters.rays_hit),
      static_cast<unsigned long long>(frame.counters.rays_rectangle),
      static_cast<unsigned long long>(frame.counters.voxels_tested),
      static_cast<unsigned long long>(frame.counters.voxels_proven_empty));
  if (kernel.prepare != nullptr) {
    std::fprintf(stderr, "%s: prepare %.3f ms (apart from frames), first frame %.3f ms\n",
                 kernel.name.c_str(), 1e3 * job.prepare_s, 1e3 * job.first_frame_s);
  }
  if (failed) set_exit_code(1);
}

}  // namespace

void add_render(CLI::App& app) {
  auto c = std::make_shared<RenderCommand>();
  auto* cmd = app.add_subcommand("render", "Render one view of a volume with one kernel");
  c->opt.add_volume(cmd);
  c->opt.add_view(cmd, true);
  c->opt.add_kernel(cmd);
  cmd->add_option("--out", c->out,
                  "The projection's image; the extension picks the format: .png (8-bit grey, "
                  "composite in RGB), .pfm, .nrrd (float), .exr (half RGBA + float depth Z, "
                  "normal N.X/N.Y/N.Z, value)");
  cmd->add_option("--json", c->json, "Write the frame's record (JSON; its camera replays it)");
  cmd->add_option("--save-camera", c->save_camera,
                  "Write the camera (JSON) for --camera: the same image bit for bit");
  cmd->add_option("--ray-image", c->ray_image,
                  "Ray image, one channel (.pfm, .nrrd, .exr, 16-bit .png): row r is k1 = k1min + "
                  "r, column c is "
                  "k2 = k2min + c, value the projection's: first_hit the discrete depth or -1, "
                  "mip the maximum, xray the sum, composite the accumulated opacity");
  cmd->add_option("--depth", c->depth,
                  "Screen depth in world units, -1 where the pixel misses: .pfm, .nrrd, .exr "
                  "(float), .png (16-bit, the map in its text chunk)");
  cmd->add_option("--ray", c->ray, "Print one ray's voxels, remainders and depths: K1,K2");
  cmd->add_option("--repeat", c->repeat, "Frames timed after one warm-up (median recorded)")
      ->capture_default_str()
      ->check(integer_in(1, 1'000'000));
  cmd->add_flag("--verify", c->verify,
                "Count visits per voxel in a separate untimed pass and check them");
  cmd->callback([c] { run(*c); });
}

}  // namespace drc::cli
