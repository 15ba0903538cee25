#include "tools/cli/options.hpp"

#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <sstream>
#include <stdexcept>

#include "harness/views.hpp"

namespace drc::cli {

void RenderOptions::add_volume(CLI::App* cmd) {
  cmd->add_option("--scene", scene, "Built-in scene (drc list): c60, molecule, spheres");
  cmd->add_option("--volume", volume,
                  "Raw volume file, x fastest; dims and dtype from a name like "
                  "head_256x256x128_uint8.raw or from --dims/--dtype");
  cmd->add_option("--dims", dims, "N or X,Y,Z: scene size, or the raw file's dims");
  cmd->add_option("--dtype", dtype, "Raw voxel type: uint8, uint16, float32");
  cmd->add_option("--seed", seed, "Seed of random scenes")->capture_default_str();
  cmd->add_option("--max-memory", max_memory_gib, "Refuse volumes larger than this many GiB")
      ->capture_default_str();
  cmd->add_option("--format", format,
                  "Volume file format: raw, nrrd, nifti, pdb, xyz (default: from the extension, "
                  "else the content)");
  cmd->add_option("--param", volume_params,
                  "NAME=VALUE parameter of a generator or molecule loader, repeatable (drc datasets)");
  cmd->add_option("--resample", resample, "Resample the volume to N or X,Y,Z");
  cmd->add_option("--filter", filter, "Resampling filter: nearest, trilinear, box")
      ->capture_default_str();
}

void RenderOptions::add_view(CLI::App* cmd, bool with_direction) {
  if (with_direction) {
    cmd->add_option("--dir", dir, "Integer direction of travel DX,DY,DZ (the paper's C - O)");
    cmd->add_option("--azimuth", azimuth, "Camera azimuth in degrees (instead of --dir)");
    cmd->add_option("--elevation", elevation, "Camera elevation in degrees (instead of --dir)");
  }
  cmd->add_option("--precision", precision,
                  "S: float directions become round(S * u / max|u|)")
      ->capture_default_str();
  cmd->add_option("--size", size, "Screen width = height in pixels (default: the volume diagonal)");
  cmd->add_option("--up", up, "Up vector UX,UY,UZ orienting the screen (default 0,0,1)");
}

void RenderOptions::add_kernel(CLI::App* cmd) {
  cmd->add_option("--kernel", kernel, "Kernel name (drc list)")->capture_default_str();
  cmd->add_option("--threshold", threshold, "A voxel is object iff value >= threshold")
      ->capture_default_str();
  cmd->add_flag("--no-early-termination", no_early_termination,
                "Walk every ray to its exit (visit all)");
  cmd->add_option("--threads", threads, "Cap oneTBB's threads (default: all cores)");
  cmd->add_option("--grain", grain, "Grain of the 2D blocked range")->capture_default_str();
  cmd->add_option("--partitioner", partitioner, "auto, simple or static")->capture_default_str();
  cmd->add_option("--step", step, "raymarch: step h in voxel units")->capture_default_str();
  cmd->add_flag("--no-refine", no_refine, "raymarch: no bisection of the iso-crossing");
  cmd->add_option("--normals", normals,
                  "Normal estimate: forward|central (z-buffer differences), gradient (volume), none")
      ->capture_default_str();
  cmd->add_option("--warp", warp, "Ray image to screen: nearest or bilinear")->capture_default_str();
  cmd->add_option("--shading", shading, "lambert (headlight) or none (hit mask)")
      ->capture_default_str();
}

VolumeSource RenderOptions::volume_source() const {
  VolumeSource src;
  src.scene = scene;
  src.file = volume;
  if (!dims.empty()) src.dims = parse_dims(dims);
  if (!dtype.empty()) src.dtype = parse_dtype(dtype);
  src.seed = seed;
  if (!(max_memory_gib > 0)) throw std::invalid_argument("--max-memory must be positive");
  src.max_bytes = static_cast<std::uint64_t>(max_memory_gib * 1073741824.0);
  if (!scene.empty() && dims.empty()) throw std::invalid_argument("--scene needs --dims");
  src.format = format;
  for (const auto& p : volume_params) parse_param(p, src.params);
  if (!resample.empty()) src.resample = parse_dims(resample);
  src.filter = parse_filter(filter);
  src.on_note = [](const std::string& note) { std::fprintf(stderr, "drc: note: %s\n", note.c_str()); };
  return src;
}

IVec3 RenderOptions::direction() const {
  const bool angles = azimuth.has_value() || elevation.has_value();
  if (!dir.empty() && angles) {
    throw std::invalid_argument("give either --dir or --azimuth/--elevation, not both");
  }
  if (!dir.empty()) return parse_direction(dir);
  if (angles) {
    return quantize_direction(direction_from_angles(azimuth.value_or(0), elevation.value_or(0)),
                              precision);
  }
  throw std::invalid_argument("give a view: --dir DX,DY,DZ or --azimuth A --elevation E");
}

Vec3 RenderOptions::up_vector() const {
  if (up.empty()) return {0, 0, 0};
  const IVec3 u = parse_direction(up);
  if (u[0] == 0 && u[1] == 0 && u[2] == 0) throw std::invalid_argument("--up must not be zero");
  return {static_cast<double>(u[0]), static_cast<double>(u[1]), static_cast<double>(u[2])};
}

RenderParams RenderOptions::params() const {
  RenderParams p;
  if (!std::isfinite(threshold)) throw std::invalid_argument("--threshold must be finite");
  p.threshold = threshold;
  p.early_termination = !no_early_termination;
  if (!(step > 0) || !std::isfinite(step)) throw std::invalid_argument("--step must be > 0");
  p.step = step;
  p.refine = !no_refine;
  return p;
}

ImageEffects RenderOptions::effects() const {
  ImageEffects e;
  e.normals = parse_normal_mode(normals);
  e.warp = parse_warp(warp);
  e.shading = parse_shading(shading);
  check_effects(e);
  return e;
}

ParallelOptions RenderOptions::parallel() const {
  ParallelOptions p;
  if (grain < 1) throw std::invalid_argument("--grain must be >= 1");
  if (threads < 0) throw std::invalid_argument("--threads must be >= 0");
  p.grain = grain;
  p.partitioner = parse_partitioner(partitioner);
  return p;
}

}  // namespace drc::cli
