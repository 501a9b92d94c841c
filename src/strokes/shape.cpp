// comicpass: a stroke's parameters, its widths along it and its filled
// shape.
#include "strokes/strokes.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace comicpass {

const ParamTable<StrokeParams>& stroke_table()
{
    using P = StrokeParams;
    static const ParamTable<P> table =
        ParamTable<P>("stroke")
            .real(&P::taper, "taper", 12.0f, 0.0f, 1000.0f,
                  "length over which a stroke narrows towards a free end "
                  "(an end no other line continues); ends against another "
                  "line, and at the frame's edge, keep their width")
            .pixel_size()
            .real(&P::end_width, "end_width", 0.15f, 0.0f, 1.0f,
                  "width left at a free end, as a fraction of the stroke's")
            .real(&P::interior, "interior", 0.7f, 0.0f, 2.0f,
                  "width of lines inside a shape (inner contours, creases, "
                  "object and material edges), as a fraction of a "
                  "silhouette's")
            .real(&P::min_length, "min_length", 3.0f, 0.0f, 1000.0f,
                  "strokes shorter than this are dropped, as the raster "
                  "lines drop specks")
            .pixel_size()
            .integer(&P::smoothing, "smoothing", 3, 0, 32,
                     "rounds of smoothing of the chained points (each "
                     "a [1 2 1] average along the stroke)")
            .real(&P::corner, "corner", 60.0f, 1.0f, 180.0f,
                  "a stroke turning more sharply than this (degrees) ends, "
                  "and another begins, as an inker lifts the pen at a "
                  "corner")
            .real(&P::tolerance, "tolerance", 0.1f, 0.0f, 10.0f,
                  "how far (px) simplifying a stroke's path may move its "
                  "outline")
            .real(&P::pressure, "pressure", 0.35f, 0.0f, 1.0f,
                  "outline.style=strokes: how much a stroke's width varies "
                  "along it, as a brush's pressure does (0: none); from "
                  "noise fixed to the surface, so it does not flicker")
            .real(&P::pressure_frequency, "pressure_frequency", 12.0f, 0.01f,
                  1000.0f,
                  "outline.style=strokes: the pressure's waves per unit of "
                  "depth along the surface (higher: faster changes)")
            .real(&P::curvature_weight, "curvature_weight", 0.5f, 0.0f, 10.0f,
                  "outline.style=strokes: thinner where the surface turns "
                  "away fast (a rim, a fold), as inkers draw them (0: no "
                  "change)")
            .path(&P::brush, "brush",
                  "outline.style=strokes: a grey PNG laid along each "
                  "stroke as a brush's texture (its height across the "
                  "stroke, repeating along it at the same scale; white "
                  "inks, black leaves paper); empty for solid strokes");
    return table;
}

namespace {

/// The fraction of the width left at arc length `s` from a free end.
float taper_at(float s, float taper, float end_width)
{
    if (!(s < taper))
        return 1.0f;
    const float t = s / taper;
    return end_width + (1.0f - end_width) * (t * (2.0f - t));
}

} // namespace

std::vector<float> stroke_widths(const Stroke& stroke,
                                 const StrokeParams& params)
{
    const std::vector<StrokePoint>& p = stroke.points;
    std::vector<float> widths(p.size());
    std::vector<float> along(p.size(), 0.0f);
    for (size_t i = 1; i < p.size(); ++i)
        along[i] =
            along[i - 1] + glm::distance(p[i - 1].position, p[i].position);
    const float length = p.empty() ? 0.0f : along.back();
    // Two free ends share the stroke: each tapers over at most half.
    const bool free_start = !stroke.closed && stroke.start == StrokeEnd::Free,
               free_end = !stroke.closed && stroke.end == StrokeEnd::Free;
    const float taper =
        std::min(params.taper, free_start && free_end ? 0.5f * length : length);
    for (size_t i = 0; i < p.size(); ++i) {
        float w =
            p[i].width * (is_interior(p[i].kind) ? params.interior : 1.0f);
        if (free_start)
            w *= taper_at(along[i], taper, params.end_width);
        if (free_end)
            w *= taper_at(length - along[i], taper, params.end_width);
        widths[i] = w;
    }
    return widths;
}

namespace {

/// The unit normals (left of the direction of travel, y down) at each
/// point, from the neighbours on either side.
std::vector<glm::vec2> normals_of(const Stroke& stroke)
{
    const std::vector<StrokePoint>& p = stroke.points;
    const size_t n = p.size();
    std::vector<glm::vec2> normals(n, glm::vec2(0.0f, -1.0f));
    glm::vec2 last(1.0f, 0.0f);
    for (size_t i = 0; i < n; ++i) {
        const size_t before = stroke.closed ? (i + n - 1) % n : (i ? i - 1 : 0);
        const size_t after =
            stroke.closed ? (i + 1) % n : std::min(i + 1, n - 1);
        const glm::vec2 d = p[after].position - p[before].position;
        const float l = glm::length(d);
        const glm::vec2 t = l > 1e-6f ? d / l : last;
        last = t;
        normals[i] = glm::vec2(t.y, -t.x);
    }
    return normals;
}

/// A half circle of radius r around c from angle `from` (radians), turning
/// by pi, without its first point.
void half_circle(std::vector<glm::vec2>& out, glm::vec2 c, float r, float from)
{
    const int steps = std::clamp(int(std::ceil(float(M_PI) * r / 0.5f)), 2, 16);
    for (int k = 1; k <= steps; ++k) {
        const float a = from + float(M_PI) * float(k) / float(steps);
        out.emplace_back(c.x + r * std::cos(a), c.y + r * std::sin(a));
    }
}

} // namespace

StrokeSides stroke_sides(const Stroke& stroke, const StrokeParams& params)
{
    const std::vector<StrokePoint>& p = stroke.points;
    const size_t n = p.size();
    StrokeSides sides;
    sides.widths = stroke_widths(stroke, params);
    sides.normals = normals_of(stroke);
    // The line lies on its front side of the edge, as the raster line
    // does, (where the chain's steps are smoothed, in between) or centred
    // on it.
    sides.centres.resize(n);
    for (size_t i = 0; i < n; ++i) {
        // (The smoothed direction is shorter at a step of the chain, and
        // fades to 0 where the line comes to be centred.)
        const float side =
            std::clamp(glm::dot(p[i].inward, sides.normals[i]) /
                           std::max(glm::length(p[i].inward), 0.5f),
                       -1.0f, 1.0f);
        sides.centres[i] =
            p[i].position + sides.normals[i] * (side * 0.5f * sides.widths[i]);
    }
    return sides;
}

std::vector<std::vector<glm::vec2>> stroke_shape(const Stroke& stroke,
                                                 const StrokeParams& params)
{
    const size_t n = stroke.points.size();
    if (n < 2)
        return {};
    const StrokeSides sides = stroke_sides(stroke, params);
    const std::vector<float>& widths = sides.widths;
    const std::vector<glm::vec2>&normals = sides.normals,
          &centres = sides.centres;
    std::vector<glm::vec2> left(n), right(n);
    for (size_t i = 0; i < n; ++i) {
        const glm::vec2 offset = normals[i] * (0.5f * widths[i]);
        left[i] = centres[i] + offset;
        right[i] = centres[i] - offset;
    }
    if (stroke.closed) {
        std::reverse(right.begin(), right.end());
        return {left, right};
    }
    // Left side forward, round over the end, right side back, round over
    // the start.
    std::vector<glm::vec2> shape = left;
    const auto angle = [](glm::vec2 v) { return std::atan2(v.y, v.x); };
    half_circle(shape, centres[n - 1], 0.5f * widths[n - 1],
                angle(normals[n - 1]));
    shape.insert(shape.end(), right.rbegin() + 1, right.rend());
    half_circle(shape, centres[0], 0.5f * widths[0], angle(-normals[0]));
    shape.pop_back(); // back at left[0]
    return {shape};
}

} // namespace comicpass
