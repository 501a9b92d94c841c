// comicpass: strokes' shapes filled into a coverage image, antialiased:
// each pixel row sampled at four sub-rows, each sub-row's spans covered
// exactly across the row, the shapes' union by the non-zero rule.
#include "strokes/strokes.h"

#include <algorithm>
#include <cmath>

namespace comicpass {

namespace {

constexpr int sub_rows = 4;

struct Edge {
    float y0, y1;   ///< y0 < y1
    float x0, dxdy; ///< x at y0, and its change per unit of y
    int winding;    ///< +1 downwards, -1 upwards
};

/// Add the coverage of [x0, x1) (pixels, fractional) to `row`, `weight` a
/// full pixel.
void cover(float* row, int width, float x0, float x1, float weight)
{
    x0 = std::max(x0, 0.0f);
    x1 = std::min(x1, float(width));
    if (!(x1 > x0))
        return;
    const int first = int(x0), last = std::min(width - 1, int(x1));
    if (first == last) {
        row[first] += (x1 - x0) * weight;
        return;
    }
    row[first] += (float(first + 1) - x0) * weight;
    for (int x = first + 1; x < last; ++x)
        row[x] += weight;
    if (last < width)
        row[last] += (x1 - float(last)) * weight;
}

} // namespace

void fill_shapes(const std::vector<std::vector<glm::vec2>>& shapes,
                 const Region& area, std::vector<float>& coverage)
{
    const int width = area.width(), height = area.height();
    coverage.assign(size_t(width) * size_t(height), 0.0f);
    std::vector<Edge> edges;
    for (const std::vector<glm::vec2>& shape : shapes)
        for (size_t i = 0; i < shape.size(); ++i) {
            glm::vec2 a = shape[i], b = shape[(i + 1) % shape.size()];
            a -= glm::vec2(float(area.xbegin), float(area.ybegin));
            b -= glm::vec2(float(area.xbegin), float(area.ybegin));
            if (!(std::isfinite(a.x) && std::isfinite(a.y) &&
                  std::isfinite(b.x) && std::isfinite(b.y)) ||
                a.y == b.y)
                continue;
            const int winding = a.y < b.y ? 1 : -1;
            if (a.y > b.y)
                std::swap(a, b);
            edges.push_back(
                {a.y, b.y, a.x, (b.x - a.x) / (b.y - a.y), winding});
        }
    // Edges by the sub-row they start at; the active ones kept as they go.
    std::sort(edges.begin(), edges.end(),
              [](const Edge& p, const Edge& q) { return p.y0 < q.y0; });
    std::vector<const Edge*> active;
    std::vector<std::pair<float, int>> crossings;
    size_t next = 0;
    const float weight = 1.0f / float(sub_rows);
    for (int s = 0; s < height * sub_rows; ++s) {
        const float y = (float(s) + 0.5f) / float(sub_rows);
        while (next < edges.size() && edges[next].y0 <= y)
            active.push_back(&edges[next++]);
        active.erase(std::remove_if(active.begin(), active.end(),
                                    [&](const Edge* e) { return e->y1 <= y; }),
                     active.end());
        crossings.clear();
        for (const Edge* e : active)
            if (e->y0 <= y)
                crossings.push_back(
                    {e->x0 + (y - e->y0) * e->dxdy, e->winding});
        std::sort(crossings.begin(), crossings.end());
        float* row = coverage.data() + size_t(s / sub_rows) * size_t(width);
        int inside = 0;
        for (size_t k = 0; k + 1 < crossings.size(); ++k) {
            inside += crossings[k].second;
            if (inside != 0)
                cover(row, width, crossings[k].first, crossings[k + 1].first,
                      weight);
        }
    }
    for (float& c : coverage)
        c = std::min(c, 1.0f);
}

} // namespace comicpass
