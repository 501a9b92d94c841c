// comicpass: the outline's lines as brushed strokes.
#include "pipeline/brushed_strokes.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "passes/common/noise.h"
#include "util/png_read.h"

namespace comicpass {

namespace {

/// The width a brush's pressure leaves at least, of the stroke's.
constexpr float least_pressure = 0.2f;
/// The largest noise coordinate the pressure reads (its lattice's
/// integers stay ints).
constexpr float noise_range = 1e7f;
/// The narrowest a fast-turning surface makes a line, of its width.
constexpr float least_turn_factor = 0.5f;

constexpr uint32_t max_brush_side = 4096;

/// The texture's value over the pixels of each of `stroke`'s segments
/// (the quad between its points' widths), the largest where two meet, in
/// `grain` (over `dw`; -1 where no segment is).
void lay_texture(const Stroke& stroke, const StrokeParams& params,
                 const BrushTexture& texture, const Region& dw,
                 std::vector<float>& grain)
{
    const size_t n = stroke.points.size();
    if (n < 2)
        return;
    const StrokeSides sides = stroke_sides(stroke, params);
    // One scale along the whole stroke: its widest width.
    float scale = 0;
    for (float w : sides.widths)
        scale = std::max(scale, w);
    if (!(scale > 0.0f))
        return;
    float along = 0;
    const size_t segments = stroke.closed ? n : n - 1;
    for (size_t i = 0; i < segments; ++i) {
        const glm::vec2 a = sides.centres[i], b = sides.centres[(i + 1) % n];
        const float wa = sides.widths[i], wb = sides.widths[(i + 1) % n];
        const glm::vec2 seg = b - a;
        const float length = glm::length(seg);
        if (!(length > 1e-6f))
            continue;
        const glm::vec2 normal = glm::vec2(seg.y, -seg.x) / length;
        const float half = 0.5f * std::max(wa, wb);
        const int x0 = std::max(dw.xbegin,
                                int(std::floor(std::min(a.x, b.x) - half))),
                  x1 = std::min(dw.xend,
                                int(std::ceil(std::max(a.x, b.x) + half)) + 1),
                  y0 = std::max(dw.ybegin,
                                int(std::floor(std::min(a.y, b.y) - half))),
                  y1 = std::min(dw.yend,
                                int(std::ceil(std::max(a.y, b.y) + half)) + 1);
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const glm::vec2 c = glm::vec2(float(x), float(y)) + 0.5f - a;
                const float t = glm::dot(c, seg) / (length * length);
                const float w = wa + (wb - wa) * t, d = glm::dot(c, normal);
                if (t < 0.0f || t > 1.0f || !(std::abs(d) <= 0.5f * w))
                    continue;
                float& g = grain[size_t(y - dw.ybegin) * size_t(dw.width()) +
                                 size_t(x - dw.xbegin)];
                g = std::max(
                    g, texture.at((along + t * length) / scale, 0.5f - d / w));
            }
        along += length;
    }
}

int index_of(const std::vector<std::string>& names, const std::string& name)
{
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : int(it - names.begin());
}

} // namespace

float BrushTexture::at(float u, float v) const
{
    if (width <= 0 || height <= 0)
        return 1.0f;
    const float along = u * float(height); // texels: a width is `height`
    const float wrapped =
        along - std::floor(along / float(width)) * float(width);
    const int x = std::clamp(int(wrapped), 0, width - 1),
              y = std::clamp(int(v * float(height)), 0, height - 1);
    return values[size_t(y) * size_t(width) + size_t(x)];
}

BrushTexture BrushTexture::load(const std::string& path)
{
    const std::string expected = fmt::format(
        "a grey or colour PNG of at most {} pixels a side, its rows across "
        "the stroke (stroke.brush)",
        max_brush_side);
    const PngPixels grey = read_png_at_most(path, 1, expected, max_brush_side);
    BrushTexture texture;
    texture.width = grey.width;
    texture.height = grey.height;
    texture.values.resize(grey.bytes.size());
    for (size_t i = 0; i < grey.bytes.size(); ++i)
        texture.values[i] = float(grey.bytes[i]) / 255.0f;
    return texture;
}

bool draws_brushed_strokes(const ParamSet& params,
                           const std::vector<std::string>& pass_names)
{
    return index_of(pass_names, "outline") >= 0 &&
           std::get<int>(params.get("outline.style")) == 1;
}

StrokeBrush stroke_brush(const ParamSet& params, const ColorManagement& color,
                         int frame_number,
                         const std::vector<std::string>& pass_names,
                         bool with_texture)
{
    StrokeBrush brush;
    brush.strokes = stroke_table().resolve(params);
    brush.ink = color.param_to_working(
        std::get<glm::vec3>(params.get("outline.ink_color")));
    brush.opacity = std::get<float>(params.get("outline.opacity"));
    // The outline's own stepped boil: a new seed every `boil` frames.
    const int boil = std::get<int>(params.get("outline.boil"));
    brush.seed = uint32_t(std::get<int>(params.get("outline.seed")));
    if (boil > 0)
        brush.seed += uint32_t(std::max(0, frame_number) / boil) * 7919u;
    brush.mask = index_of(pass_names, "outline");
    if (with_texture && !brush.strokes.brush.empty())
        brush.texture = std::make_shared<const BrushTexture>(
            BrushTexture::load(brush.strokes.brush));
    return brush;
}

void warn_of_what_strokes_leave_out(const ParamSet& params, bool vector_output,
                                    bool object_looks,
                                    const std::string& source,
                                    const WarningSink& warnings)
{
    if (std::get<int>(params.get("outline.ink_mode")) == 1)
        warnings.warn(source, "strokes are drawn in outline.ink_color: "
                              "outline.ink_mode=darken is for the field of "
                              "ink (outline.style=field) of a raster output");
    if (vector_output && draws_brushed_strokes(params, {"outline"}) &&
        !std::get<std::string>(params.get("stroke.brush")).empty())
        warnings.warn(source, "stroke.brush is laid in raster outputs only: "
                              "the strokes of an SVG or PDF are solid");
    if (object_looks)
        warnings.warn(source,
                      "the strokes are drawn with the run's outline "
                      "settings: object looks change the fills under them, "
                      "not their lines");
}

void brush_widths(std::vector<Stroke>& strokes, const StrokeBrush& brush)
{
    const PerlinNoise noise(brush.seed);
    const StrokeParams& p = brush.strokes;
    for (Stroke& stroke : strokes)
        for (StrokePoint& point : stroke.points) {
            // Waves of a size on screen whatever the depth: the surface's
            // coordinates in units of the depth.
            const float scale =
                p.pressure_frequency / std::max(point.depth, 1e-6f);
            const glm::vec3 at = point.surface * scale;
            // (Coordinates past any a frame holds, or not numbers, as a
            // hostile file may give, get no wave.)
            const bool usable = std::abs(at.x) < noise_range &&
                                std::abs(at.y) < noise_range &&
                                std::abs(at.z) < noise_range;
            const float wave =
                usable ? std::clamp(noise(at.x, at.y, at.z), -1.0f, 1.0f)
                       : 0.0f;
            const float pressure =
                std::max(least_pressure, 1.0f + p.pressure * wave);
            const float turn =
                std::max(least_turn_factor,
                         1.0f / (1.0f + p.curvature_weight * point.curvature));
            point.width *=
                std::isfinite(pressure * turn) ? pressure * turn : 1.0f;
        }
}

void paint_strokes(Canvas& frame, const std::vector<EdgeCrossing>& edges,
                   const StrokeBrush& brush)
{
    const Region& dw = frame.data_window();
    std::vector<Stroke> strokes = chain_strokes(edges, dw, brush.strokes);
    const StrokeParams& p = brush.strokes;
    std::vector<std::vector<glm::vec2>> shapes;
    std::vector<float> grain;
    if (brush.texture)
        grain.assign(size_t(dw.width()) * size_t(dw.height()), -1.0f);
    brush_widths(strokes, brush);
    for (Stroke& stroke : strokes) {
        for (std::vector<glm::vec2>& shape : stroke_shape(stroke, p))
            shapes.push_back(std::move(shape));
        if (brush.texture)
            lay_texture(stroke, p, *brush.texture, dw, grain);
    }
    std::vector<float> coverage;
    fill_shapes(shapes, dw, coverage);
    // The texture over the strokes' bodies; their round ends as they are.
    for (size_t i = 0; i < grain.size(); ++i)
        if (grain[i] >= 0.0f)
            coverage[i] *= grain[i];
    const glm::vec3 ink = brush.ink;
    const bool masks = frame.has_masks() && brush.mask >= 0;
    for (int y = dw.ybegin; y < dw.yend; ++y)
        for (int x = dw.xbegin; x < dw.xend; ++x) {
            const float c =
                coverage[size_t(y - dw.ybegin) * size_t(dw.width()) +
                         size_t(x - dw.xbegin)] *
                brush.opacity;
            if (!(c > 0.0f))
                continue;
            float* f = frame.rgba(x, y);
            for (int k = 0; k < 3; ++k)
                f[k] = f[k] * (1.0f - c) + ink[k] * c;
            f[3] = f[3] * (1.0f - c) + c;
            if (masks)
                *frame.mask(brush.mask, x, y) = c;
        }
}

BrushedStrokeSink::BrushedStrokeSink(const Region& data_window,
                                     const Region& display_window,
                                     const std::vector<std::string>& mask_names,
                                     bool masks, const StrokeBrush& brush,
                                     StripSink& inner)
    : m_frame(data_window, display_window, mask_names, masks), m_brush(brush),
      m_inner(inner)
{
}

void BrushedStrokeSink::write(Canvas& strip)
{
    const Region& dw = m_frame.data_window();
    const size_t width = size_t(dw.width());
    for (int y = strip.rows_begin(); y < strip.rows_end(); ++y) {
        const float* from = strip.rgba(dw.xbegin, y);
        std::copy(from, from + 4 * width, m_frame.rgba(dw.xbegin, y));
        if (m_frame.has_masks() && strip.has_masks())
            for (size_t m = 0; m < strip.mask_names().size(); ++m) {
                const float* mask = strip.mask(int(m), dw.xbegin, y);
                std::copy(mask, mask + width,
                          m_frame.mask(int(m), dw.xbegin, y));
            }
        if (const LineEdges* edges = strip.edges())
            m_edges.insert(m_edges.end(), edges->row(y).begin(),
                           edges->row(y).end());
    }
}

void BrushedStrokeSink::finish()
{
    paint_strokes(m_frame, m_edges, m_brush);
    m_inner.write(m_frame);
    m_inner.finish();
}

} // namespace comicpass
