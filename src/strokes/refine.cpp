// comicpass: a chained stroke refined: smoothed to sub-pixel precision,
// cut at its sharp corners, simplified.
#include "strokes/refine.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace comicpass {

namespace {

/// The most points simplify() searches at once.
constexpr size_t simplify_span = 1024;

/// The turn (radians) at point i, over two points each side.
float turn_at(const std::vector<StrokePoint>& p, size_t i, bool closed)
{
    const size_t n = p.size();
    if (!closed && (i < 2 || i + 2 >= n))
        return 0.0f;
    const glm::vec2 a = p[i].position - p[(i + n - 2) % n].position,
                    b = p[(i + 2) % n].position - p[i].position;
    const float la = glm::length(a), lb = glm::length(b);
    if (!(la > 0.0f && lb > 0.0f))
        return 0.0f;
    return std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0f, 1.0f));
}

} // namespace

void smooth(Stroke& stroke, int rounds)
{
    std::vector<StrokePoint>& p = stroke.points;
    const size_t n = p.size();
    if (n < 3)
        return;
    std::vector<StrokePoint> before;
    for (int r = 0; r < rounds; ++r) {
        before = p;
        for (size_t i = 0; i < n; ++i) {
            if (!stroke.closed && (i == 0 || i + 1 == n))
                continue;
            const StrokePoint &a = before[(i + n - 1) % n], &b = before[i],
                              &c = before[(i + 1) % n];
            p[i].position =
                (a.position + 2.0f * b.position + c.position) * 0.25f;
            p[i].width = (a.width + 2.0f * b.width + c.width) * 0.25f;
            p[i].light = (a.light + 2.0f * b.light + c.light) * 0.25f;
            p[i].curvature =
                (a.curvature + 2.0f * b.curvature + c.curvature) * 0.25f;
            p[i].inward = (a.inward + 2.0f * b.inward + c.inward) * 0.25f;
        }
    }
}

void split_at_corners(Stroke stroke, float corner, std::vector<Stroke>& out)
{
    const std::vector<StrokePoint>& p = stroke.points;
    const size_t n = p.size();
    std::vector<size_t> cuts;
    for (size_t i = 0; i < n; ++i) {
        const float t = turn_at(p, i, stroke.closed);
        if (t > corner && t >= turn_at(p, (i + n - 1) % n, stroke.closed) &&
            t > turn_at(p, (i + 1) % n, stroke.closed))
            cuts.push_back(i);
    }
    if (cuts.empty()) {
        out.push_back(std::move(stroke));
        return;
    }
    // Points [from, to], wrapping round a loop (all of it and back to
    // `from` when to == from).
    const auto piece = [&](size_t from, size_t to, StrokeEnd start,
                           StrokeEnd end) {
        Stroke s;
        s.object = stroke.object;
        s.material = stroke.material;
        s.kind = stroke.kind;
        s.start = start;
        s.end = end;
        const size_t count = to > from ? to - from + 1 : to + n - from + 1;
        for (size_t k = 0; k < count; ++k)
            s.points.push_back(p[(from + k) % n]);
        out.push_back(std::move(s));
    };
    if (stroke.closed) {
        for (size_t k = 0; k < cuts.size(); ++k)
            piece(cuts[k], cuts[(k + 1) % cuts.size()], StrokeEnd::Junction,
                  StrokeEnd::Junction);
        return;
    }
    size_t from = 0;
    StrokeEnd start = stroke.start;
    for (size_t cut : cuts) {
        piece(from, cut, start, StrokeEnd::Junction);
        from = cut;
        start = StrokeEnd::Junction;
    }
    piece(from, n - 1, start, stroke.end);
}

void simplify(Stroke& stroke, float tolerance)
{
    std::vector<StrokePoint>& p = stroke.points;
    if (tolerance <= 0.0f || p.size() < 3)
        return;
    const auto point = [&](size_t i) {
        return glm::vec3(p[i].position, 0.5f * p[i].width);
    };
    std::vector<char> keep(p.size(), 0);
    keep.front() = keep.back() = 1;
    // In spans of at most simplify_span points, each end kept: a span's
    // search is quadratic at worst (a spiral), the frame's then linear.
    std::vector<std::pair<size_t, size_t>> spans;
    for (size_t a = 0; a + 1 < p.size(); a += simplify_span) {
        const size_t b = std::min(a + simplify_span, p.size() - 1);
        keep[b] = 1;
        spans.push_back({a, b});
    }
    while (!spans.empty()) {
        const auto [a, b] = spans.back();
        spans.pop_back();
        const glm::vec3 pa = point(a), ab = point(b) - pa;
        const float ab2 = glm::dot(ab, ab);
        float farthest = 0.0f;
        size_t at = a;
        for (size_t i = a + 1; i < b; ++i) {
            const glm::vec3 ap = point(i) - pa;
            const float t = ab2 > 0.0f
                                ? std::clamp(glm::dot(ap, ab) / ab2, 0.0f, 1.0f)
                                : 0.0f;
            const float d = glm::length(ap - t * ab);
            if (d > farthest) {
                farthest = d;
                at = i;
            }
        }
        if (farthest > tolerance) {
            keep[at] = 1;
            spans.push_back({a, at});
            spans.push_back({at, b});
        }
    }
    size_t kept = 0;
    for (size_t i = 0; i < p.size(); ++i)
        if (keep[i])
            p[kept++] = p[i];
    p.resize(kept);
}

float Stroke::length() const
{
    float total = 0.0f;
    for (size_t i = 1; i < points.size(); ++i)
        total += glm::distance(points[i - 1].position, points[i].position);
    if (closed && points.size() > 1)
        total += glm::distance(points.back().position, points.front().position);
    return total;
}

} // namespace comicpass
