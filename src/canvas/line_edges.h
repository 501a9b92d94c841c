// comicpass: the edges the outline's lines are drawn from, as the outline
// pass finds them between neighbouring pixels: what strokes are chained
// from (strokes/) and vector outputs draw.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "util/region.h"

namespace comicpass {

/// What kind of line an edge draws, in the order that wins where two
/// kinds are as strong.
enum class EdgeKind : uint8_t {
    Silhouette, ///< a surface against the empty background
    Occlusion,  ///< a surface in front of a farther one (a depth step)
    Contour,    ///< an inner occluding contour (n . v turning away)
    Object,     ///< two objects meeting without a depth step
    Material,   ///< two materials of one object
    Crease,     ///< a fold of one surface (the normals' angle)
};
inline constexpr int edge_kinds = 6;

/// The SVG class and the documentation's name of each kind.
inline const char* edge_kind_name(EdgeKind kind)
{
    static const char* const names[edge_kinds] = {
        "silhouette", "occlusion", "contour", "object", "material", "crease"};
    return names[int(kind)];
}

/// Silhouettes and occlusion edges outline a shape; the other kinds lie
/// inside it.
inline bool is_interior(EdgeKind kind) { return kind >= EdgeKind::Contour; }

/// An edge between pixel (x, y) and its neighbour to the right (axis 0) or
/// below (axis 1): where the outline pass finds a line between them.
/// What it carries is read at the front pixel, the one the line is drawn
/// on (the nearer across a depth step).
struct EdgeCrossing {
    int32_t x = 0, y = 0;
    uint8_t axis = 0;
    EdgeKind kind = EdgeKind::Silhouette;
    /// 0: (x, y) is the front pixel, 1: its neighbour; the line lies on
    /// the front pixel's side. 2: the line is centred on the edge (a
    /// crease, or outline.side=both), with the nearer pixel's values.
    uint8_t front = 0;
    float strength = 0; ///< the outline's edge, 0 .. 1
    /// The line's width in pixels there: the look's, from the depth, the
    /// light and the frame size.
    float width = 0;
    float depth = 0;
    float object = 0, material = 0; ///< the front pixel's IDs
    float light = 1;                ///< diffuse intensity (1 = white)
    /// How fast the front surface turns away across the edge: radians per
    /// pixel of the normal's turn towards the edge (0 flat).
    float curvature = 0;
    /// The front pixel's position, in the G-buffer's space.
    float surface[3] = {0, 0, 0};
};

/// The edges of the rows a canvas holds, one list per row in x order: each
/// row is written by the one region that paints it, so the lists are the
/// same whatever the thread count or strip size.
class LineEdges {
public:
    /// Hold rows [begin, end), empty.
    void set_rows(int begin, int end)
    {
        m_rows_begin = begin;
        m_rows.resize(size_t(std::max(0, end - begin)));
        for (std::vector<EdgeCrossing>& row : m_rows)
            row.clear();
    }
    int rows_begin() const { return m_rows_begin; }
    int rows_end() const { return m_rows_begin + int(m_rows.size()); }
    std::vector<EdgeCrossing>& row(int y)
    {
        return m_rows[size_t(y - m_rows_begin)];
    }
    const std::vector<EdgeCrossing>& row(int y) const
    {
        return m_rows[size_t(y - m_rows_begin)];
    }
    /// Whether the outline draws its raster lines as well (false: the
    /// lines are drawn from these edges instead, by a vector output).
    bool raster_lines = false;

private:
    int m_rows_begin = 0;
    std::vector<std::vector<EdgeCrossing>> m_rows;
};

} // namespace comicpass
