#include "harness/render/render.hpp"

#include <algorithm>

namespace drc {

namespace {
// Sizes and clears the frame for a projection (0..3 as RayImage::reset takes it).
void size_frame(const KernelInfo& kernel, const View& view, const Screen& screen, int projection,
                bool exact_sum, Frame& frame) {
  if (kernel.space == IndexSpace::rays) {
    frame.rays.reset(view, projection, exact_sum);
    ScreenImage& s = frame.screen;
    if (s.width != screen.width || s.height != screen.height ||
        s.hit.size() != static_cast<std::size_t>(screen.width) * screen.height) {
      s.reset(screen.width, screen.height);
    }
  } else {
    frame.screen.reset(screen.width, screen.height);
  }
  frame.counters = {};
}
}  // namespace

void prepare_frame(const KernelInfo& kernel, const View& view, const Screen& screen, Frame& frame) {
  size_frame(kernel, view, screen, 0, false, frame);
}

void prepare_frame(const KernelInfo& kernel, const KernelInput& in, Frame& frame) {
  const bool exact = in.params.projection == Projection::xray && in.volume.dtype() != DType::f32 &&
                     in.params.attenuation == 0.0;
  size_frame(kernel, in.view, in.screen, static_cast<int>(in.params.projection), exact, frame);
}

void finish_screen(const KernelInfo& kernel, const KernelInput& in, Frame& frame,
                   const ImageEffects& effects, StageTimes* times) {
  StageTimes local;
  run_image_stages(kernel, in, frame.rays, frame.screen, frame.stage_buffers, effects, local);
  if (times != nullptr) *times = local;
}

void complete_params(RenderParams& params, const Volume& volume) {
  if (params.projection != Projection::composite || !params.transfer.points.empty()) return;
  double top = 0;
  with_voxels(volume, [&](const auto* v) {
    for (std::uint64_t i = 0; i < volume.voxel_count(); ++i)
      top = std::max(top, static_cast<double>(v[i]));
  });
  params.transfer = default_transfer_function(top);
}

void render_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                  Frame& frame, VisitCounts* visits, const ImageEffects& effects,
                  StageTimes* times) {
  std::shared_ptr<const void> prepared;
  KernelInput input = in;
  if (input.prepared == nullptr && kernel.prepare != nullptr) {
    prepared = prepare_kernel(kernel, in.volume, in.view, in.params);
    input.prepared = prepared.get();
  }
  check_kernel_projection(kernel, input.params);
  prepare_frame(kernel, input, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, input, parallel, buffers, frame.counters);
  finish_screen(kernel, input, frame, effects, times);
}

Frame render_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                   VisitCounts* visits, const ImageEffects& effects, StageTimes* times) {
  Frame frame;
  render_frame(kernel, in, parallel, frame, visits, effects, times);
  return frame;
}

}  // namespace drc
