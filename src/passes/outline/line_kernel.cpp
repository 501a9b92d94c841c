// comicpass: the outline's line kernel: the line alpha four centres at a
// time over their taps, and run() over a region.
#include "passes/outline/outline_state.h"

#include <algorithm>
#include <cmath>

#include "util/simd4.h"

namespace comicpass::outline {

vfloat4 OutlineState::pixel_alpha4(const GBuffer& gb, const SampleTile& tile,
                                   const std::vector<int>& tap_offsets, int x,
                                   int y, int lanes, QuietBelow quiet) const
{
    size_t centre[4];
    if (m_p.distortion <= 0) {
        for (int l = 0; l < 4; ++l)
            centre[l] = tile.index(x + l, y);
        return line_alpha4(tile, tap_offsets, centre, true, lanes, quiet);
    }
    const Region& dw = gb.data_window();
    int ix[4], iy[4];
    float fx[4], fy[4];
    for (int l = 0; l < 4; ++l) {
        // The whole and fractional offsets of the offset alone, so they are
        // the same wherever the surface is in the frame.
        const glm::vec2 d =
            l < lanes ? wobble(tile, x + l, y) : glm::vec2(0.0f);
        const glm::vec2 whole = glm::floor(d);
        ix[l] = x + l + int(whole.x);
        iy[l] = y + int(whole.y);
        fx[l] = d.x - whole.x;
        fy[l] = d.y - whole.y;
    }
    // The corners in a fixed order, each clamped to the data window.
    vfloat4 alpha = vfloat4::Zero();
    for (int corner = 0; corner < 4; ++corner) {
        const int cx = corner & 1, cy = corner >> 1;
        float weight[4];
        for (int l = 0; l < 4; ++l) {
            weight[l] =
                (cx ? fx[l] : 1.0f - fx[l]) * (cy ? fy[l] : 1.0f - fy[l]);
            centre[l] =
                tile.index(std::clamp(ix[l] + cx, dw.xbegin, dw.xend - 1),
                           std::clamp(iy[l] + cy, dw.ybegin, dw.yend - 1));
        }
        if (weight[0] == 0 && weight[1] == 0 && weight[2] == 0 &&
            weight[3] == 0)
            continue; // a whole-pixel offset: this corner adds nothing
        alpha += vfloat4(weight) *
                 line_alpha4(tile, tap_offsets, centre, false, lanes, quiet);
    }
    return alpha;
}

// One SIMD kernel, kept whole although longer than the 80 lines a function
// is held to: the four lanes' taps, their early retirement and the line's
// smoothstep share registers across the loop, and the result must stay
// bit-identical to the scalar reference (tests/testkit/reference_outline);
// split into functions, that state would pass through memory.
vfloat4 OutlineState::line_alpha4(const SampleTile& tile,
                                  const std::vector<int>& tap_offsets,
                                  const size_t centre[4], bool contiguous,
                                  int lanes, QuietBelow quiet) const
{
    using F = SampleTile::Field;
    const CentreSetups setups = centre_setups(tile, centre, contiguous, lanes);
    // Every tap's difference below where the line starts, and nothing else
    // to ink: each tap's edge is +0, and so is the alpha.
    const vbool4 quiet_lanes =
        quiet_centres(tile, centre, contiguous, setups, quiet);
    if (OIIO::simd::all(quiet_lanes))
        return vfloat4::Zero();
    vbool4 active = !quiet_lanes;
    // The reach, dearer, only once a tap is to be read.
    float lane_reach[4] = {};
    for (int l = 0; l < lanes; ++l)
        if (active[l])
            lane_reach[l] = centre_reach(tile, centre[l]);
    const vbool4 has_line = active;
    // One load a field for four side-by-side pixels, else one per lane.
    auto load = [&](F f, int offset) {
        return tile.four(f, centre, contiguous, offset);
    };
    const vfloat4 reach(lane_reach), lo = setups.lo, hi = setups.hi;
    const vfloat4 zero = vfloat4::Zero(), one = vfloat4::One();
    const vfloat4 fringe(line_fringe(m_p.antialias));
    const bool near_side = m_p.side == LineSide::Near && m_has_depth;
    const bool plane_metric = m_p.metric == EdgeMetric::Plane && m_has_normal;
    const bool creases = m_has_normal && m_p.normal_weight > 0;
    const vfloat4 pcx = load(F::Px, 0), pcy = load(F::Py, 0),
                  pcz = load(F::Pz, 0);
    const vfloat4 dc = load(F::Depth, 0);
    const vfloat4 ncx = load(F::Nx, 0), ncy = load(F::Ny, 0),
                  ncz = load(F::Nz, 0);
    const vfloat4 oc = load(F::Object, 0), mc = load(F::Material, 0);
    const vbool4 c_bg = load(F::Background, 0) != zero;
    const vfloat4 object_weight(m_p.object_weight),
        material_weight(m_p.material_weight);
    const vfloat4 min_crease(m_cos_min_crease),
        crease_span(m_cos_max_crease - m_cos_min_crease);
    const vfloat4 normal_weight(m_p.normal_weight);
    const bool flat_skips_crease = m_cos_max_crease - m_cos_min_crease < 0.0f;
    const vfloat4 span = hi - lo;
    const vfloat4 facing_c = load(F::Facing, 0),
                  contour_weight(m_p.contour_weight), jump_lo(contour_jump_lo),
                  jump_span(contour_jump_hi - contour_jump_lo),
                  gap_lo = vfloat4(contour_gap_lo) * lo,
                  gap_span = vfloat4(contour_gap_hi - contour_gap_lo) * lo;
    // The weights' tap-independent parts, summed in the scalar order:
    // (reach + fringe) - distance, (0.5 reach + 1) - distance.
    const vfloat4 line_reach = reach + fringe;
    const vfloat4 crease_reach = m_p.antialias
                                     ? vfloat4(0.5f) * reach + one
                                     : vfloat4(0.5f) * reach + vfloat4(0.5f);

    vfloat4 best = zero;
    for (size_t t = 0; t < m_taps.size(); ++t) {
        const vfloat4 distance(m_taps[t].distance);
        // Taps are sorted by distance, so a pixel's weight only falls from
        // here: a lane is done once it cannot gain.
        const vfloat4 w =
            m_p.antialias
                ? clamp4(line_reach - distance, zero, one)
                : OIIO::simd::select(distance <= line_reach, one, zero);
        active &= !(w <= best);
        if (OIIO::simd::none(active))
            break;
        const int offset = tap_offsets[t];
        const vbool4 q_bg = load(F::Background, offset) != zero;
        // Silhouette against the background; nothing between two
        // background pixels.
        const vbool4 silhouette = c_bg | q_bg;
        vfloat4 edge = OIIO::simd::select(c_bg & q_bg, zero, one);
        vfloat4 lane_best = best;
        if (OIIO::simd::any(active & (!silhouette))) {
            const vfloat4 dq = load(F::Depth, offset);
            // A neighbour in front belongs to the other side of the edge.
            const vbool4 behind = near_side ? dq >= dc : vbool4::True();
            const vfloat4 dx = load(F::Px, offset) - pcx,
                          dy = load(F::Py, offset) - pcy,
                          dz = load(F::Pz, offset) - pcz;
            const vfloat4 nqx = load(F::Nx, offset), nqy = load(F::Ny, offset),
                          nqz = load(F::Nz, offset);
            vfloat4 d;
            if (plane_metric)
                d = max4(OIIO::simd::abs(dx * ncx + dy * ncy + dz * ncz),
                         OIIO::simd::abs(dx * nqx + dy * nqy + dz * nqz));
            else
                d = OIIO::simd::sqrt(dx * dx + dy * dy + dz * dz);
            // Most taps lie on the centre's own surface, below where every
            // line starts: their smoothstep is +0, without its division.
            vfloat4 surface_edge = OIIO::simd::any(active & !(d < lo))
                                       ? smoothstep4(lo, span, d)
                                       : zero;
            // An ID that is not known (NaN: an index pass's value between
            // two indices, see round_index_ids()) draws no ID edge: the
            // position step above must find the edge there.
            const auto id_edge = [&](F field, const vfloat4& centre_id) {
                const vfloat4 q = load(field, offset);
                return (q != centre_id) & (q == q) & (centre_id == centre_id);
            };
            if (m_has_object)
                surface_edge = OIIO::simd::select(
                    id_edge(F::Object, oc), max4(surface_edge, object_weight),
                    surface_edge);
            if (m_has_material)
                surface_edge = OIIO::simd::select(
                    id_edge(F::Material, mc),
                    max4(surface_edge, material_weight), surface_edge);
            // The near sheet of an inner contour: the neighbour behind
            // faces the camera more than the centre, across a small step.
            // (No lane's jump above contour_jump_lo: each lane's term is
            // +0, or NaN, and max4() keeps surface_edge either way.)
            if (m_contours) {
                const vfloat4 jump = load(F::Facing, offset) - facing_c;
                if (OIIO::simd::any(active & (jump > jump_lo)))
                    surface_edge = max4(surface_edge,
                                        smoothstep4(jump_lo, jump_span, jump) *
                                            smoothstep4(gap_lo, gap_span, d) *
                                            contour_weight);
            }
            edge = OIIO::simd::select(
                silhouette, edge,
                OIIO::simd::select(behind, surface_edge, zero));
            // A crease joins two faces of one surface, so it has no near
            // side: both sides draw, each with half the width, and the line
            // is centred on it. A neighbour across a depth edge in front is
            // another surface, not a crease.
            // With the crease's span below 0 (the cosine falls as the
            // angle grows), normals at or within min_crease of each other
            // give +0: no lane that draws gains, and best stays.
            const vfloat4 normals = ncx * nqx + ncy * nqy + ncz * nqz;
            // Only active lanes: a crease's weight can exceed the line
            // weight that retired a lane (at reach < 1).
            const vbool4 draws = active & (!silhouette) & (behind | (d < lo));
            if (creases &&
                (!flat_skips_crease ||
                 OIIO::simd::any(draws & !(normals >= min_crease)))) {
                const vfloat4 crease =
                    smoothstep4(min_crease, crease_span, normals) *
                    normal_weight;
                const vfloat4 wc =
                    m_p.antialias ? clamp4(crease_reach - distance, zero, one)
                                  : OIIO::simd::select(distance <= crease_reach,
                                                       one, zero);
                lane_best =
                    OIIO::simd::select(draws, max4(best, crease * wc), best);
            }
        }
        // A retired lane's w * edge is at most w, so at most its best: no
        // select needed (lanes without a line are zeroed at the end).
        best = max4(lane_best, w * edge);
    }
    return OIIO::simd::select(has_line, best * vfloat4(m_p.opacity), zero);
}

const ScratchVector<float>&
OutlineState::line_alphas(const GBuffer& gb, const Region& area,
                          OutlineScratch& buffers) const
{
    const int x0 = area.xbegin, x1 = area.xend, y0 = area.ybegin,
              y1 = area.yend, w = area.width();
    ScratchVector<float>& alpha = buffers.alpha;
    alpha.resize(size_t(w) * size_t(y1 - y0));
    // Columns of tiles whose samples (with the taps' reach around them)
    // stay in the core's cache; pixels four at a time.
    constexpr int tile_columns = 256;
    const int margin = tap_reach(m_taps) + wobble_reach(m_p);
    const int stride = (std::min(tile_columns, w) + 3) / 4 * 4 + 2 * margin;
    std::vector<int>& tap_offsets = buffers.tap_offsets;
    tap_offsets.resize(m_taps.size());
    for (size_t t = 0; t < m_taps.size(); ++t)
        tap_offsets[t] = m_taps[t].dy * stride + m_taps[t].dx;
    SampleTile& tile = buffers.tile;
    // Quiet windows are found around undistorted centres.
    const bool find_quiet = m_p.distortion <= 0,
               short_windows = find_quiet && m_short_reach < margin;
    for (int tx0 = x0; tx0 < x1; tx0 += tile_columns) {
        const int tx1 = std::min(x1, tx0 + tile_columns);
        gather(gb,
               Region(tx0 - margin, tx0 - margin + stride, y0 - margin,
                      y1 + margin),
               tile);
        const int groups = (tx1 - tx0 + 3) / 4;
        const bool wide_bounds =
            find_quiet &&
            (!short_windows || has_wide_lines(tile, tx0, tx1, y0, y1));
        if (find_quiet)
            quiet_limits(tile, margin, y0, y1, groups, wide_bounds, buffers);
        for (int y = y0; y < y1; ++y)
            for (int x = tx0; x < tx1; x += 4) {
                const int lanes = std::min(4, tx1 - x);
                const size_t group =
                    size_t(y - y0) * size_t(groups) + size_t((x - tx0) / 4);
                const auto window = [&](const ScratchVector<float>& below,
                                        const ScratchVector<float>& stats) {
                    return QuietWindow{below[group], stats.data() + group,
                                       buffers.stat_stride};
                };
                // (A bound not computed is never read: no line is wide.)
                const QuietWindow any_width =
                    wide_bounds ? window(buffers.quiet, buffers.extremes)
                                : QuietWindow{};
                const QuietBelow quiet{
                    any_width,
                    short_windows
                        ? window(buffers.quiet_short, buffers.extremes_short)
                        : any_width,
                    buffers.origin};
                const vfloat4 a =
                    pixel_alpha4(gb, tile, tap_offsets, x, y, lanes, quiet);
                for (int l = 0; l < lanes; ++l)
                    alpha[size_t(y - y0) * size_t(w) + size_t(x + l - x0)] =
                        a[l];
            }
    }
    return alpha;
}

void OutlineState::run(const GBuffer& gb, const PaintTarget& target,
                       const Region& roi, Scratch& scratch) const
{
    // Line alpha over the region plus a 1 px ring, so despeckling can see
    // every neighbour without depending on how the frame was split.
    const Region& dw = gb.data_window();
    const int ring = m_p.despeckle ? 1 : 0;
    const int x0 = std::max(dw.xbegin, roi.xbegin - ring),
              x1 = std::min(dw.xend, roi.xend + ring);
    const int y0 = std::max(dw.ybegin, roi.ybegin - ring),
              y1 = std::min(dw.yend, roi.yend + ring);
    const int w = x1 - x0;
    // The scheduler's, kept from region to region: a fresh buffer per
    // region is a large allocation (mmap and munmap, with page faults and
    // TLB shootdowns every time).
    OutlineScratch& buffers = scratch.get<OutlineScratch>();
    if (LineEdges* edges = target.edges()) {
        record_crossings(gb, roi, buffers, *edges);
        if (!edges->raster_lines)
            return; // drawn from the edges instead
    }
    const ScratchVector<float>& alpha =
        line_alphas(gb, Region(x0, x1, y0, y1), buffers);
    auto at = [&](int x, int y) {
        return alpha[size_t(y - y0) * size_t(w) + size_t(x - x0)];
    };

    const bool darken = m_p.ink_mode == InkMode::Darken && gb.has(Role::Albedo);
    target.paint_with([&](const auto& painter) {
        for (int y = roi.ybegin; y < roi.yend; ++y)
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                float a = at(x, y);
                // Most pixels have no line, and the scheduler has cleared
                // the region's mask to +0 already.
                if (a == 0.0f && !std::signbit(a))
                    continue;
                if (a > 0.0f && m_p.despeckle) {
                    float neighbour = 0.0f;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx)
                            if ((dx || dy) && x + dx >= x0 && x + dx < x1 &&
                                y + dy >= y0 && y + dy < y1)
                                neighbour =
                                    std::max(neighbour, at(x + dx, y + dy));
                    if (neighbour < 0.1f)
                        a = 0.0f;
                }
                if (a <= 0.0f) {
                    painter.set_mask(x, y, a);
                    continue;
                }
                glm::vec3 ink = m_color;
                if (darken)
                    ink = gb.vec3(Role::Albedo, x, y) * m_p.darken;
                painter.paint(x, y, ink, a);
            }
    });
}

} // namespace comicpass::outline
