// comicpass: strokes, the outline's lines as an inker draws them: the
// edges the outline pass finds between pixels (canvas/line_edges.h)
// chained into ordered polylines, each with two ends, one object, and a
// width along it that tapers only where the line ends freely.
#pragma once

#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <comicpass/params.h>

#include "canvas/line_edges.h"
#include "util/region.h"

namespace comicpass {

/// The parameters of stroke.*.
struct StrokeParams {
    float taper;      ///< px over which a free end narrows to a point
    float end_width;  ///< the width left at a free end, of the stroke's
    float interior;   ///< interior lines' width, of a silhouette's
    float min_length; ///< px: shorter strokes are dropped
    int smoothing;    ///< rounds of [1 2 1] smoothing of the chained points
    float corner; ///< degrees: a sharper turn ends one stroke, starts another
    float tolerance; ///< px: how far simplification may move the path
    // Brushed strokes (outline.style=strokes) only:
    float pressure;           ///< how much the width varies along a stroke
    float pressure_frequency; ///< its waves per unit of depth on the surface
    float curvature_weight;   ///< narrower where the surface turns away fast
    std::string brush;        ///< a brush texture PNG, or ""
};

/// The parameter table of stroke.*.
const ParamTable<StrokeParams>& stroke_table();

/// A point of a stroke, in the frame's pixel coordinates (pixel (x, y)
/// covers [x, x + 1) x [y, y + 1)), with what the line is drawn from there.
struct StrokePoint {
    glm::vec2 position{0.0f};
    float width = 0; ///< px, the look's before the taper and interior
    float depth = 0;
    float light = 1;
    float curvature = 0;
    /// Where on the surface the line is drawn from (the front pixel's
    /// position, in the G-buffer's space).
    glm::vec3 surface{0.0f};
    /// Towards the side the line is drawn on (the front surface's), of
    /// length 1; 0 for a line centred on its edge.
    glm::vec2 inward{0.0f};
    EdgeKind kind = EdgeKind::Silhouette;
};

/// How a stroke ends: freely (it tapers), where another line goes on (a
/// junction: it runs behind an occluder or meets another object's line),
/// or at the frame's edge.
enum class StrokeEnd : uint8_t { Free, Junction, Frame };

struct Stroke {
    std::vector<StrokePoint> points;
    float object = 0, material = 0;
    EdgeKind kind = EdgeKind::Silhouette; ///< the kind of most of its length
    bool closed = false;
    StrokeEnd start = StrokeEnd::Free, end = StrokeEnd::Free;
    float length() const;
};

/// The crossings of every row of a frame with data window `dw`, in row
/// order (each row in x order, as LineEdges holds them), chained into
/// strokes. The same crossings give the same strokes, in the same order.
std::vector<Stroke> chain_strokes(const std::vector<EdgeCrossing>& crossings,
                                  const Region& dw, const StrokeParams& params);

/// A stroke's centre line (on the side of its edge the line is drawn on),
/// the unit normals there (left of its direction, y down) and its widths.
struct StrokeSides {
    std::vector<glm::vec2> centres, normals;
    std::vector<float> widths;
};
StrokeSides stroke_sides(const Stroke& stroke, const StrokeParams& params);

/// The filled shape of a stroke: closed polygons (one for an open stroke,
/// with round or tapered ends; two of opposite turn for a closed one, the
/// ring between them), to be filled by the non-zero rule.
std::vector<std::vector<glm::vec2>> stroke_shape(const Stroke& stroke,
                                                 const StrokeParams& params);

/// The coverage (0 .. 1) of the union of `shapes` (closed polygons filled
/// by the non-zero rule, in pixel coordinates) over the pixels of `area`,
/// row by row: exact along each row, four samples down each pixel.
void fill_shapes(const std::vector<std::vector<glm::vec2>>& shapes,
                 const Region& area, std::vector<float>& coverage);

/// The stroke's width at each of its points: the look's, narrower inside
/// a shape, tapered towards its free ends.
std::vector<float> stroke_widths(const Stroke& stroke,
                                 const StrokeParams& params);

} // namespace comicpass
