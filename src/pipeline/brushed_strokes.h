// comicpass: the outline's lines as brushed strokes (outline.style=strokes),
// painted over the whole frame once every strip's edges are in (internal).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include <comicpass/color.h>
#include <comicpass/params.h>
#include <comicpass/warnings.h>

#include "canvas/canvas.h"
#include "output/frame_writer.h"
#include "strokes/strokes.h"

namespace comicpass {

/// A brush's texture (stroke.brush): grey values 0 .. 1 (white inks), its
/// rows across the stroke, its columns along it.
struct BrushTexture {
    int width = 0, height = 0;
    std::vector<float> values;
    /// The value at (u, v): u repeats every width/height widths along the
    /// stroke (u in widths), v is 0 on the stroke's left, 1 on its right.
    float at(float u, float v) const;
    /// Read the PNG at `path`; an input Error saying what was expected.
    static BrushTexture load(const std::string& path);
};

/// How brushed strokes are painted.
struct StrokeBrush {
    StrokeParams strokes{};
    glm::vec3 ink{0.0f}; ///< the working space's
    float opacity = 1;
    /// The pressure's noise: outline.seed, new every outline.boil frames.
    uint32_t seed = 0;
    int mask = -1; ///< the outline's mask on the canvas; -1: none
    std::shared_ptr<const BrushTexture> texture; ///< null: solid strokes
};

/// Whether `params` ask for the outline as brushed strokes (and the plan
/// runs the outline).
bool draws_brushed_strokes(const ParamSet& params,
                           const std::vector<std::string>& pass_names);

/// The brush of `params` for frame `frame_number` of a sequence; its
/// texture (stroke.brush) read only `with_texture` (a raster output's).
StrokeBrush stroke_brush(const ParamSet& params, const ColorManagement& color,
                         int frame_number,
                         const std::vector<std::string>& pass_names,
                         bool with_texture = true);

/// Warn on `warnings`, for `source`, of what strokes (a vector output's,
/// or brushed ones) leave out of what `params` ask: outline.ink_mode=darken,
/// a brush texture in a vector output, object looks' outline settings.
void warn_of_what_strokes_leave_out(const ParamSet& params, bool vector_output,
                                    bool object_looks,
                                    const std::string& source,
                                    const WarningSink& warnings);

/// Each point's width varied by the brush's pressure (noise at its point on
/// the surface) and narrowed where the surface turns away fast.
void brush_widths(std::vector<Stroke>& strokes, const StrokeBrush& brush);

/// The strokes of `edges` (a frame's, in row order) painted over `frame`,
/// which holds every row: each point's width varied by the pressure (noise
/// at its point on the surface) and narrowed where the surface turns away
/// fast, then the shapes' union filled, antialiased, in the ink.
void paint_strokes(Canvas& frame, const std::vector<EdgeCrossing>& edges,
                   const StrokeBrush& brush);

/// A sink that holds the frame whole: each strip is copied in with its
/// edges, and at the end the strokes are painted over it and the whole
/// frame goes to `inner`.
class BrushedStrokeSink final : public StripSink {
public:
    BrushedStrokeSink(const Region& data_window, const Region& display_window,
                      const std::vector<std::string>& mask_names, bool masks,
                      const StrokeBrush& brush, StripSink& inner);
    void write(Canvas& strip) override;
    void finish() override;

private:
    Canvas m_frame;
    std::vector<EdgeCrossing> m_edges;
    StrokeBrush m_brush;
    StripSink& m_inner;
};

} // namespace comicpass
