// comicpass: the outline's edges between neighbouring pixels, for strokes:
// the kernel's tests with the one tap a pixel away, from each side, with
// what the line is drawn from at the front pixel.
#include "passes/outline/outline_state.h"

#include <algorithm>
#include <cmath>

#include "util/simd4.h"

namespace comicpass::outline {

namespace {

/// The strength of a pair's edge from which it is a line: the kernel's
/// faint lines too, drawn narrower by their strength.
constexpr float crossing_strength = 0.25f;

/// How many pixels past the neighbour an inner contour's depth step is
/// looked for.
constexpr int contour_reach = 2;

glm::vec3 normal_at(const OutlineState::SampleTile& tile, size_t i)
{
    using F = OutlineState::SampleTile::Field;
    return {tile.field(F::Nx)[i], tile.field(F::Ny)[i], tile.field(F::Nz)[i]};
}

/// The kind that wins: the stronger, then the earlier kind.
void keep_stronger(OutlineState::PairEdge& best, float strength, EdgeKind kind)
{
    if (strength > best.strength ||
        (strength == best.strength && strength > 0 && kind < best.kind)) {
        best.strength = strength;
        best.kind = kind;
    }
}

} // namespace

void OutlineState::gather_thresholds(const SampleTile& tile,
                                     EdgeScratch& scratch) const
{
    const size_t n = tile.plane;
    scratch.lo.resize(n + 3);
    scratch.hi.resize(n + 3);
    scratch.empty.resize(n + 3);
    for (size_t i = 0; i < n; i += 4) {
        const size_t centre[4] = {i};
        const int lanes = int(std::min<size_t>(4, n - i));
        const CentreSetups s = centre_setups(tile, centre, true, lanes);
        s.lo.store(scratch.lo.data() + i);
        s.hi.store(scratch.hi.data() + i);
        for (int l = 0; l < 4; ++l)
            scratch.empty[i + size_t(l)] = s.empty[l] ? 1 : 0;
    }
}

float OutlineState::gradual_crease(const SampleTile& tile, size_t a,
                                   size_t b) const
{
    using F = SampleTile::Field;
    const auto normal = [&](size_t i) { return normal_at(tile, i); };
    const size_t step = b - a, before = a - step, after = b + step;
    for (size_t i : {before, after})
        if (tile.field(F::Background)[i] != 0.0f)
            return 0.0f;
    // The pair where the normals turn most along the axis (the first of
    // two that turn alike): one line, not one for each pair of the fold.
    const float here = glm::dot(normal(a), normal(b));
    if (!(here < glm::dot(normal(before), normal(a)) &&
          here <= glm::dot(normal(b), normal(after))))
        return 0.0f;
    return smoothstep(m_cos_min_crease, m_cos_max_crease,
                      glm::dot(normal(before), normal(after)));
}

OutlineState::PairEdge OutlineState::edge_towards(const SampleTile& tile,
                                                  const EdgeScratch& scratch,
                                                  size_t c, size_t q,
                                                  float wide_crease) const
{
    using F = SampleTile::Field;
    PairEdge best{0.0f, EdgeKind::Silhouette};
    const auto at = [&](F f, size_t i) { return tile.field(f)[i]; };
    const bool c_bg = at(F::Background, c) != 0.0f,
               q_bg = at(F::Background, q) != 0.0f;
    if (scratch.empty[c] || (c_bg && q_bg))
        return best;
    if (c_bg || q_bg)
        return {1.0f, EdgeKind::Silhouette};
    const float lo = scratch.lo[c], hi = scratch.hi[c];
    const float dc = at(F::Depth, c), dq = at(F::Depth, q);
    const bool near_side = m_p.side == LineSide::Near && m_has_depth;
    const bool behind = !near_side || dq >= dc;
    const glm::vec3 pc(at(F::Px, c), at(F::Py, c), at(F::Pz, c));
    const glm::vec3 nc(at(F::Nx, c), at(F::Ny, c), at(F::Nz, c)),
        nq(at(F::Nx, q), at(F::Ny, q), at(F::Nz, q));
    const bool plane_metric = m_p.metric == EdgeMetric::Plane && m_has_normal;
    const auto distance = [&](size_t i) {
        const glm::vec3 step =
            glm::vec3(at(F::Px, i), at(F::Py, i), at(F::Pz, i)) - pc;
        return plane_metric ? std::max(std::abs(glm::dot(step, nc)),
                                       std::abs(glm::dot(step, nq)))
                            : glm::length(step);
    };
    const float d = distance(q);
    if (behind) {
        keep_stronger(best, smoothstep(lo, hi, d), EdgeKind::Occlusion);
        const auto id_differs = [&](F field) {
            const float a = at(field, c), b = at(field, q);
            return a != b && a == a && b == b;
        };
        if (m_has_object && id_differs(F::Object))
            keep_stronger(best, m_p.object_weight, EdgeKind::Object);
        if (m_has_material && id_differs(F::Material))
            keep_stronger(best, m_p.material_weight, EdgeKind::Material);
        // An inner contour's sheets meet at the jump in n . v between q
        // and c, but its step in depth shows over the few pixels beyond,
        // as the kernel's taps see it.
        const float jump = at(F::Facing, q) - at(F::Facing, c);
        if (m_contours && jump > contour_jump_lo) {
            const size_t step = q - c; // (modular: q may come before c)
            float gap = d;
            for (int k = 1; k <= contour_reach; ++k)
                gap = std::max(gap, distance(q + size_t(k) * step));
            keep_stronger(
                best,
                smoothstep(contour_jump_lo, contour_jump_hi, jump) *
                    smoothstep(contour_gap_lo * lo, contour_gap_hi * lo, gap) *
                    m_p.contour_weight,
                EdgeKind::Contour);
        }
    }
    if (m_has_normal && m_p.normal_weight > 0 && (behind || d < lo))
        keep_stronger(best,
                      std::max(smoothstep(m_cos_min_crease, m_cos_max_crease,
                                          glm::dot(nc, nq)),
                               wide_crease) *
                          m_p.normal_weight,
                      EdgeKind::Crease);
    return best;
}

bool OutlineState::touching(const SampleTile& tile, const EdgeScratch& scratch,
                            size_t a, size_t b, EdgeKind kind) const
{
    using F = SampleTile::Field;
    if (!m_has_depth || !m_has_object || kind == EdgeKind::Silhouette ||
        kind == EdgeKind::Occlusion || kind == EdgeKind::Contour)
        return false;
    const float oa = tile.field(F::Object)[a], ob = tile.field(F::Object)[b];
    const float step =
        std::abs(tile.field(F::Depth)[a] - tile.field(F::Depth)[b]);
    return oa != ob && oa == oa && ob == ob &&
           step < std::min(scratch.hi[a], scratch.hi[b]);
}

float OutlineState::turn_rate(const SampleTile& tile, size_t front,
                              size_t inner) const
{
    using F = SampleTile::Field;
    const auto normal = [&](size_t i) { return normal_at(tile, i); };
    if (!m_has_normal || tile.field(F::Background)[inner] != 0.0f)
        return 0.0f;
    const glm::vec3 a = normal(front), b = normal(inner);
    const float lengths = glm::length(a) * glm::length(b);
    if (!(lengths > 0.0f))
        return 0.0f;
    return std::acos(std::clamp(glm::dot(a, b) / lengths, -1.0f, 1.0f));
}

void OutlineState::tile_crossings(const SampleTile& tile,
                                  const EdgeScratch& scratch, int x0, int x1,
                                  int y0, int y1, LineEdges& edges) const
{
    using F = SampleTile::Field;
    const Region& dw = tile.source->data_window();
    const bool creases = m_has_normal && m_p.normal_weight > 0;
    for (int y = y0; y < y1; ++y) {
        std::vector<EdgeCrossing>& row = edges.row(y);
        for (int x = x0; x < x1; ++x)
            for (uint8_t axis = 0; axis < 2; ++axis) {
                const int qx = x + (axis == 0), qy = y + (axis == 1);
                if (qx >= dw.xend || qy >= dw.yend)
                    continue;
                const size_t a = tile.index(x, y), b = tile.index(qx, qy);
                // A fold the kernel's taps see over a few pixels, whose
                // normals turn too little from one pixel to the next.
                const float wide_crease =
                    creases ? gradual_crease(tile, a, b) : 0.0f;
                const PairEdge from_a = edge_towards(tile, scratch, a, b,
                                                     wide_crease),
                               from_b = edge_towards(tile, scratch, b, a,
                                                     wide_crease);
                // The stronger side's, and of two as strong the earlier
                // kind (where objects meet at a fold, an object edge).
                const bool b_draws = from_b.strength > from_a.strength ||
                                     (from_b.strength == from_a.strength &&
                                      from_b.kind < from_a.kind);
                const PairEdge& edge = b_draws ? from_b : from_a;
                if (!(edge.strength >= crossing_strength))
                    continue;
                // The kernel centres a crease on its edge, and both sides
                // draw where outline.side=both; the line is the nearer
                // pixel's all the same. Where two objects touch, which is
                // nearer is the samples' noise: the line is the one with
                // the lower ID's, all along.
                const bool centred = edge.kind == EdgeKind::Crease ||
                                     m_p.side == LineSide::Both || !m_has_depth;
                const bool b_front =
                    touching(tile, scratch, a, b, edge.kind)
                        ? tile.field(F::Object)[b] < tile.field(F::Object)[a]
                    : centred ? m_has_depth && tile.field(F::Depth)[b] <
                                                   tile.field(F::Depth)[a]
                              : b_draws;
                const size_t front = b_front ? b : a, back = b_front ? a : b;
                // The front pixel's neighbour away from the edge.
                const size_t inner = front + front - back;
                const int fx = b_front ? qx : x, fy = b_front ? qy : y;
                EdgeCrossing crossing;
                crossing.x = x;
                crossing.y = y;
                crossing.axis = axis;
                crossing.kind = edge.kind;
                crossing.front = centred ? 2 : b_front ? 1 : 0;
                crossing.strength = edge.strength;
                // The raster line's ink across it: `reach` whole pixels
                // and its antialiased fringe (line_fringe()).
                // A fainter edge, which the kernel inks partly, draws a
                // narrower stroke of the same ink.
                const float width = (centre_reach(tile, front) +
                                     line_fringe(m_p.antialias) - 0.5f) *
                                    std::min(1.0f, edge.strength);
                // (A depth that is not a number gives no width.)
                crossing.width = std::isfinite(width) ? width : 0.0f;
                crossing.depth = tile.field(F::Depth)[front];
                crossing.object = tile.field(F::Object)[front];
                crossing.material = tile.field(F::Material)[front];
                crossing.light = m_light_weighted
                                     ? m_light.diffuse(*tile.source, fx, fy)
                                     : 1.0f;
                crossing.curvature = turn_rate(tile, front, inner);
                crossing.surface[0] = tile.field(F::Px)[front];
                crossing.surface[1] = tile.field(F::Py)[front];
                crossing.surface[2] = tile.field(F::Pz)[front];
                row.push_back(crossing);
            }
    }
}

void OutlineState::record_crossings(const GBuffer& gb, const Region& roi,
                                    OutlineScratch& buffers,
                                    LineEdges& edges) const
{
    // Each pair reads its two pixels, the pixel beyond each (the
    // curvature) and contour_reach more for a contour's step, clamped as
    // the kernel's are.
    constexpr int margin = 2 + contour_reach, tile_columns = 256;
    SampleTile& tile = buffers.tile;
    for (int tx0 = roi.xbegin; tx0 < roi.xend; tx0 += tile_columns) {
        const int tx1 = std::min(roi.xend, tx0 + tile_columns);
        gather(gb,
               Region(tx0 - margin, tx1 + margin, roi.ybegin - margin,
                      roi.yend + margin),
               tile);
        gather_thresholds(tile, buffers.edges);
        tile_crossings(tile, buffers.edges, tx0, tx1, roi.ybegin, roi.yend,
                       edges);
    }
}

} // namespace comicpass::outline
