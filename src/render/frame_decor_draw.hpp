#pragma once
// The drawing half of render/frame_decor.hpp, private to src/render: called by the frame
// renderer on its Cairo context.
#include "electrodem/render/frame_decor.hpp"
#include "electrodem/render/frame_render.hpp"

#include <cairo.h>

namespace electrodem::render::detail {

/// Tints where each field of decor acts only in part of space (a half-space, a box), with a
/// dashed boundary; drawn under the particles.
void drawFieldRegions(cairo_t* cr, const Camera& cam, const FrameDecor& decor);

/// The scale bar and the field rows (top right), the axes and the species legend (top left);
/// drawn over the particles.
void drawOverlays(cairo_t* cr, const Camera& cam, const FrameDecor& decor);

} // namespace electrodem::render::detail
