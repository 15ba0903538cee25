#include "tools/cli/render_mpi.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "harness/dist/mpi_render.hpp"
#include "harness/experiment/record.hpp"
#include "harness/io/image_io.hpp"
#include "harness/verify/verify_frame.hpp"
#include "tools/cli/commands.hpp"

namespace drc::cli {

bool render_under_mpi() {
  return launched_by_mpi();
}

void render_mpi(const RenderOptions& opt, const RenderOutputs& o) {
  const MpiSession session;
  try {
    MpiRenderJob job;
    job.kernel = opt.kernel;
    job.params = opt.params();
    job.parallel = opt.parallel();
    job.effects = opt.effects();
    if (!opt.spacing.empty()) {
      throw std::invalid_argument("--spacing is not supported under mpirun yet (voxel units only)");
    }
    job.direction = opt.direction();
    job.up = opt.up_vector();
    {
      const ScreenFrame f = opt.screen_frame();
      if (f.width != f.height || f.zoom != 1.0 || f.pan[0] != 0 || f.pan[1] != 0 || opt.fit ||
          !opt.eye.empty() || !opt.look_at.empty() || !opt.camera_file.empty() ||
          !opt.background.empty()) {
        throw std::invalid_argument(
            "under mpirun the screen is square and unzoomed: --size W only (no WxH, --zoom, "
            "--pan, --fit, --eye, --look-at, --camera, --background)");
      }
      job.screen_size = f.width;
    }
    job.source = opt.volume_source();
    job.repeat = o.repeat;
    job.verify = o.verify;
    if (!o.ray.empty())
      throw std::invalid_argument(
          "--ray prints one ray of the whole volume: run it without mpirun");
    if (o.out.empty() && o.json.empty() && o.ray_image.empty() && o.depth.empty() && !o.verify) {
      throw std::invalid_argument(
          "nothing to do: give --out, --json, --ray-image, --depth or --verify");
    }
    const ThreadLimit limit(opt.threads);
    const MpiRenderResult r = mpi_render(session, job);
    if (!r.root) return;
    const Frame& frame = r.frame;
    const View view(r.dims, job.direction);
    TimeSummary times{r.frame_s};
    FrameFacts facts = opt.frame_facts(find_kernel(job.kernel), r.dims, r.dtype);
    facts.view = &view;
    facts.screen = &r.screen;
    facts.load_s = r.load_s;
    facts.params = job.params;
    facts.times = times;
    facts.stages = r.stages;
    facts.first_frame_s = r.first_frame_s;
    facts.counters = frame.counters;
    nlohmann::json rec = frame_record(facts);
    rec["mpi"] = r.mpi;
    if (o.verify) {  // the bricks' verdict, in the record shape of verify_frame
      FrameVerdict verdict;
      verdict.ok = r.verified;
      verdict.message = r.first_bad;
      verdict.visits = r.verification;
      verdict.checks = verdict.visits["checks"].get<std::string>();
      verdict.visits.erase("checks");
      add_verdict(rec, verdict);
      if (!r.verified) std::fprintf(stderr, "drc: verification failed: %s\n", r.first_bad.c_str());
    }
    OutputSet outputs;  // all or none
    if (!o.out.empty()) outputs.add(o.out, encode_png(projection_image(frame.screen)));
    if (!o.depth.empty())
      outputs.add(o.depth, encode_pfm(r.screen.width, r.screen.height, frame.screen.depth));
    if (!o.ray_image.empty()) {
      outputs.add(o.ray_image,
                  encode_pfm(static_cast<int>(frame.rays.cols), static_cast<int>(frame.rays.rows),
                             ray_projection_values(frame.rays, job.params.projection)));
    }
    if (!o.json.empty()) outputs.add(o.json, rec.dump(2) + "\n");
    outputs.commit();
    std::fprintf(
        stderr,
        "%s on %d MPI ranks: %s median %.3f ms, rays hit %llu of %llu, voxels tested %llu (%llu by "
        "the ranks), "
        "%llu bytes reduced\n",
        job.kernel.c_str(), session.size(), view.describe().c_str(), 1e3 * times.median(),
        static_cast<unsigned long long>(frame.counters.rays_hit),
        static_cast<unsigned long long>(frame.counters.rays_rectangle),
        static_cast<unsigned long long>(frame.counters.voxels_tested),
        static_cast<unsigned long long>(r.mpi["voxels_tested"].get<std::uint64_t>()),
        static_cast<unsigned long long>(r.mpi["bytes_passed_to_reduce"].get<std::uint64_t>()));
    if (!r.verified) set_exit_code(1);
  } catch (const std::exception& e) {
    // Every rank throws alike (harness/dist/mpi_render.hpp): rank 0 reports, the others only exit.
    if (session.rank() == 0) throw;
    set_exit_code(2);
  }
}

}  // namespace drc::cli
