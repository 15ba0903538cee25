// A frame from end to end: the parallel cast (harness/render/cast.hpp), then the image stages
// (harness/render/stages.hpp: normals, the warp onto the screen, shading), with the frame's
// buffers kept across frames by whoever keeps the Frame.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/render/cast.hpp"
#include "harness/render/effects.hpp"
#include "harness/render/ray_geometry.hpp"
#include "harness/render/stages.hpp"

namespace drc {

// The frame's screen is the image stages' output, and they rely on what they left in it: a nearest
// warp without normals writes no normals over the zeros it wrote in the frame before (12 of the 25
// bytes it stores per pixel). Code that writes into `screen` itself between frames calls
// screen.reset first.
struct Frame {
  RayImage rays;       // ray-space kernels only
  ScreenImage screen;  // every kernel
  Counters counters;
  StageBuffers stage_buffers;  // the image stages' scratch, kept across frames
};

/// Sizes the frame's buffers for the kernel's index space (first-hit buffers only) and clears what
/// the kernel expects cleared: the ray image of a ray-space kernel (whose screen is only sized:
/// the warp writes every pixel), the screen of a pixel-space kernel. Storage of the same size is
/// reused, so a steady frame allocates nothing.
void prepare_frame(const KernelInfo& kernel, const View& view, const Screen& screen, Frame& frame);
/// The same plus the buffers of in.params.projection.
void prepare_frame(const KernelInfo& kernel, const KernelInput& in, Frame& frame);

/// The image stages after the cast (run_image_stages on the frame's own buffers). `effects` picks
/// the normal estimate, the warp and the shading; `times` receives the stages that ran and their
/// seconds.
void finish_screen(const KernelInfo& kernel, const KernelInput& in, Frame& frame,
                   const ImageEffects& effects = {}, StageTimes* times = nullptr);

/// Fills what a projection needs from the volume when the caller left it out: composite without a
/// transfer function gets default_transfer_function(the volume's maximum value).
void complete_params(RenderParams& params, const Volume& volume);

/// prepare_frame + cast + finish_screen into `frame`, reusing its buffers (a loop of frames calls
/// this one). If `in.prepared` is null and the kernel has a preparation, it is run first (untimed
/// callers only; timed callers prepare once and pass it in). `visits` non-null selects the
/// kernels' verification path.
void render_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                  Frame& frame, VisitCounts* visits = nullptr, const ImageEffects& effects = {},
                  StageTimes* times = nullptr);
/// The same into a new frame.
Frame render_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                   VisitCounts* visits = nullptr, const ImageEffects& effects = {},
                   StageTimes* times = nullptr);

}  // namespace drc
