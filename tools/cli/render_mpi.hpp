// drc render under mpirun (built only with -DDRC_MPI=ON): the same options as one process; the
// sort-last engine is harness/dist/mpi_render.hpp, rank 0 writes the same files.
#pragma once
#include <string>

#include "tools/cli/options.hpp"

namespace drc::cli {

struct RenderOutputs {
  std::string out, json, ray_image, depth, ray;
  int repeat = 1;
  bool verify = false;
};

/// True when drc was started by mpirun: `drc render` then takes the MPI path.
bool render_under_mpi();
void render_mpi(const RenderOptions& opt, const RenderOutputs& outputs);

}  // namespace drc::cli
