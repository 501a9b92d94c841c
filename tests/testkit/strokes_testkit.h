// comicpass tests: the outline's edges and strokes of a frame, as a vector
// output draws them.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <comicpass/plan.h>

#include "canvas/canvas.h"
#include "gbuffer/gbuffer.h"
#include "strokes/strokes.h"

namespace comicpass::testkit {

/// The outline's edges of the frame, as a vector output collects them:
/// painted in strips of `strip_rows` (0: the whole frame) by `threads`
/// threads, in regions of `region_rows`.
std::vector<EdgeCrossing> frame_crossings(const GBuffer& gb, const Plan& plan,
                                          int threads = 0, int region_rows = 64,
                                          int strip_rows = 0);

/// The strokes of the outline (with `sets`) of the file at `path`, at the
/// look's pixel sizes for its height, as a run draws them.
std::vector<Stroke>
strokes_of(const std::string& path,
           const std::vector<std::pair<std::string, std::string>>& sets = {});

/// run_plan(), with the outline's lines as brushed strokes where `params`
/// ask for them (outline.style=strokes), painted as render_file() paints
/// them: the edges of every row, then the strokes over the frame.
Canvas run_plan_with_strokes(const Plan& plan, const ParamSet& params,
                             const GBuffer& gb, int threads);

/// The ink a stroke lays: the area of its filled shape, in pixels.
double ink_area(const Stroke& stroke, const StrokeParams& params);

} // namespace comicpass::testkit
