// comicpass: the outline's quiet windows: groups of four centres whose
// whole window provably inks nothing, so no tap of theirs is read.
#include "passes/outline/outline_state.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "passes/common/window_extremes.h"
#include "util/simd4.h"

namespace comicpass::outline {

namespace {

using F = OutlineState::SampleTile::Field;

// The fields whose extremes over a window bound what its taps can see.
enum Stat {
    PxLo,
    PxHi,
    PyLo,
    PyHi,
    PzLo,
    PzHi,
    NxLo,
    NxHi,
    NyLo,
    NyHi,
    NzLo,
    NzHi,
    OffsetLo,
    OffsetHi,
    Length2Lo,
    Length2Hi, // unused
    InksLo,    // unused
    InksHi,
    FacingLo, // unused (inner contours need only the greatest)
    FacingHi,
    stats
};

// Per pixel of the tile: the offset of its tangent plane from `origin`,
// s = (P - origin) . n, |n|^2, and whether it, or its pair with the next
// pixel across or down, could ink whatever the distances (a background
// pixel, an ID boundary, a value that is not finite: v - v is 0 only for
// a finite v). Four pixels at a time, over whole planes rounded up to
// fours (the tile's planes have room after the last). Returns the three
// planes, one after another, `padded` floats each.
float* derive_planes(const OutlineState::SampleTile& tile,
                     const glm::vec3& origin, ScratchVector<float>& derived,
                     size_t& padded)
{
    const size_t plane = tile.plane, stride = size_t(tile.stride),
                 tile_rows = plane / stride;
    const float *px = tile.field(F::Px), *py = tile.field(F::Py),
                *pz = tile.field(F::Pz), *nx = tile.field(F::Nx),
                *ny = tile.field(F::Ny), *nz = tile.field(F::Nz),
                *object = tile.field(F::Object),
                *material = tile.field(F::Material),
                *background = tile.field(F::Background);
    padded = (plane + 3) / 4 * 4;
    derived.resize(3 * padded);
    float* offset = derived.data();
    float* length2 = offset + padded;
    float* inks = length2 + padded;
    const vfloat4 ox(origin.x), oy(origin.y), oz(origin.z);
    for (size_t i = 0; i < padded; i += 4) {
        const vfloat4 x(px + i), y(py + i), z(pz + i), a(nx + i), b(ny + i),
            c(nz + i);
        ((x - ox) * a + (y - oy) * b + (z - oz) * c).store(offset + i);
        (a * a + b * b + c * c).store(length2 + i);
        const vfloat4 sum =
            x + y + z + a + b + c + vfloat4(object + i) + vfloat4(material + i);
        OIIO::simd::select((vfloat4(background + i) != vfloat4::Zero()) |
                               !(sum - sum == vfloat4::Zero()),
                           vfloat4::One(), vfloat4::Zero())
            .store(inks + i);
    }
    const auto differ = [&](size_t i, size_t j) {
        return ((object[i] != object[j]) | (material[i] != material[j])) ? 1.0f
                                                                         : 0.0f;
    };
    for (size_t r = 0; r < tile_rows; ++r)
        for (size_t i = r * stride; i + 1 < (r + 1) * stride; ++i)
            inks[i] = std::max(inks[i], differ(i, i + 1));
    for (size_t i = 0; i + stride < plane; ++i)
        inks[i] = std::max(inks[i], differ(i, i + stride));
    return offset;
}

// A row's least and greatest value over each four columns.
void column_extremes(const float* row, size_t stride, size_t tile_groups,
                     float* out_lo, float* out_hi)
{
    size_t g = 0;
    for (; 4 * g + 16 <= stride; g += 4) { // four groups at once
        vfloat4 a(row + 4 * g), b(row + 4 * g + 4), c(row + 4 * g + 8),
            d(row + 4 * g + 12);
        OIIO::simd::transpose(a, b, c, d);
        OIIO::simd::min(OIIO::simd::min(a, b), OIIO::simd::min(c, d))
            .store(out_lo + g);
        OIIO::simd::max(OIIO::simd::max(a, b), OIIO::simd::max(c, d))
            .store(out_hi + g);
    }
    for (; g < tile_groups; ++g) {
        out_lo[g] = out_hi[g] = row[4 * g];
        for (size_t x = 4 * g + 1; x < std::min(stride, 4 * g + 4); ++x) {
            out_lo[g] = std::min(out_lo[g], row[x]);
            out_hi[g] = std::max(out_hi[g], row[x]);
        }
    }
}

vfloat4 norm3(const vfloat4& x, const vfloat4& y, const vfloat4& z)
{
    return OIIO::simd::sqrt(x * x + y * y + z * z);
}

// What both proofs (a group's, a centre's) read of a window's extremes for
// their bounds and the room the bounds' rounding needs: how far its
// positions spread, how far they reach from the tile's origin, and its
// longest normal. `v(stat)` is a stat's four values.
struct WindowSpan {
    vfloat4 position_range, reach_from_origin, longest_normal;
};

template <class Stats>
WindowSpan window_span(const Stats& v, const glm::vec3& origin)
{
    using OIIO::simd::abs;
    using OIIO::simd::max;
    const auto far_from = [&](Stat low, float from) {
        return max(abs(v(low) - vfloat4(from)),
                   abs(v(Stat(low + 1)) - vfloat4(from)));
    };
    return {norm3(v(PxHi) - v(PxLo), v(PyHi) - v(PyLo), v(PzHi) - v(PzLo)),
            norm3(far_from(PxLo, origin.x), far_from(PyLo, origin.y),
                  far_from(PzLo, origin.z)),
            norm3(far_from(NxLo, 0.0f), far_from(NyLo, 0.0f),
                  far_from(NzLo, 0.0f))};
}

// A bound on the taps' differences, with room for the rounding of the
// kernel's sums and of the bound's own.
vfloat4 with_rounding_room(const vfloat4& bound, const WindowSpan& span)
{
    return bound * vfloat4(1.001f) +
           vfloat4(1e-5f) * (span.position_range + span.reach_from_origin) *
               OIIO::simd::max(vfloat4::One(), span.longest_normal);
}

// The n_c . n_q below which a crease might start: cos(min_crease), with
// room for the rounding of the kernel's dot products.
vfloat4 crease_start(float cos_min_crease, const WindowSpan& span)
{
    return vfloat4(cos_min_crease) +
           vfloat4(1e-3f) *
               OIIO::simd::max(vfloat4::One(),
                               span.longest_normal * span.longest_normal);
}

} // namespace

// Each field's least and greatest value over every centre group's window:
// over each four columns of the tile, then the window's rows (2 reach + 1),
// then its columns (the 2 reach + 4 of four centres' taps, rounded out to
// whole fours). The tile's first column is the first group's first less
// the margin; a window of `reach` starts `inset` = margin - reach pixels
// further in, on both axes.
void OutlineState::window_stats(const SampleTile& tile, int reach, int inset,
                                size_t rows, int groups,
                                const float* const* inputs, size_t in_fours,
                                OutlineScratch& scratch,
                                ScratchVector<float>& extremes) const
{
    const size_t stride = size_t(tile.stride), tile_rows = tile.plane / stride,
                 tile_groups = (stride + 3) / 4, first_four = size_t(inset) / 4,
                 last_four = size_t(inset + 2 * reach + 3) / 4,
                 tall = size_t(2 * reach + 1), windows = tile_rows - tall + 1;
    scratch.column.resize(2 * tile_rows * tile_groups);
    scratch.window.resize(2 * windows * tile_groups);
    // (The last four's unused lanes hold whatever they held: never read.)
    extremes.resize(stats * in_fours);
    const auto lo = [](float a, float b) { return std::min(a, b); };
    const auto hi = [](float a, float b) { return std::max(a, b); };
    // n . v is read only where inner contours are drawn.
    const int fields = m_contours ? stats / 2 : stats / 2 - 1;
    for (int f = 0; f < fields; ++f) {
        float* column_lo = scratch.column.data();
        float* column_hi = column_lo + tile_rows * tile_groups;
        for (size_t r = 0; r < tile_rows; ++r)
            column_extremes(inputs[f] + r * stride, stride, tile_groups,
                            column_lo + r * tile_groups,
                            column_hi + r * tile_groups);
        float* window_lo = scratch.window.data();
        float* window_hi = window_lo + windows * tile_groups;
        window_reduce(column_lo, tile_rows, tall, tile_groups, window_lo,
                      scratch.prefix, scratch.suffix, lo);
        window_reduce(column_hi, tile_rows, tall, tile_groups, window_hi,
                      scratch.prefix, scratch.suffix, hi);
        for (int side = 0; side < 2; ++side) {
            const float* window = side ? window_hi : window_lo;
            float* stat = extremes.data() + size_t(2 * f + side) * in_fours;
            for (size_t r = 0; r < rows; ++r) {
                const float* w = window + (r + size_t(inset)) * tile_groups;
                float* out = stat + r * size_t(groups);
                std::copy_n(w + first_four, groups, out);
                for (size_t j = first_four + 1; j <= last_four; ++j)
                    for (size_t g = 0; g < size_t(groups); ++g)
                        out[g] = side ? std::max(out[g], w[g + j])
                                      : std::min(out[g], w[g + j]);
            }
        }
    }
}

// From the window extremes, four groups at a time: the distance below
// which every tap's difference is sure to lie, or +inf where a tap might
// meet something else that inks.
void OutlineState::quiet_bounds(const glm::vec3& origin, size_t in_fours,
                                const ScratchVector<float>& extremes,
                                ScratchVector<float>& quiet_below) const
{
    const bool plane_metric = m_p.metric == EdgeMetric::Plane && m_has_normal;
    const bool creases = m_has_normal && m_p.normal_weight > 0;
    quiet_below.resize(in_fours);
    for (size_t i = 0; i < in_fours; i += 4) { // four groups at a time
        const auto v = [&](Stat k) {
            return vfloat4(extremes.data() + size_t(k) * in_fours + i);
        };
        const WindowSpan span = window_span(v, origin);
        const vfloat4 normal_range =
            norm3(v(NxHi) - v(NxLo), v(NyHi) - v(NyLo), v(NzHi) - v(NzLo));
        // Crease lines start where n_c . n_q falls to cos(min_crease); it
        // is at least |n|^2 - |n_c - n_q|^2 / 2 for the shortest normal.
        vbool4 quiet = v(InksHi) == vfloat4::Zero();
        if (creases)
            quiet &=
                v(Length2Lo) - vfloat4(0.5f) * normal_range * normal_range >
                crease_start(m_cos_min_crease, span);
        // A tap's difference is at most |P_q - P_c| (times |n| off the
        // tangent planes); off the planes it is also at most the spread of
        // the plane offsets plus |P - origin| |n_c - n_q|, small on flat
        // ground however wide the window spans it.
        vfloat4 bound = span.position_range;
        if (plane_metric)
            bound = OIIO::simd::min(span.position_range * span.longest_normal,
                                    v(OffsetHi) - v(OffsetLo) +
                                        span.reach_from_origin * normal_range);
        const vfloat4 limit = with_rounding_room(bound, span);
        // A NaN limit compares false with every lo: no skip.
        OIIO::simd::select(quiet, limit,
                           vfloat4(std::numeric_limits<float>::infinity()))
            .store(quiet_below.data() + i);
    }
}

void OutlineState::quiet_limits(const SampleTile& tile, int margin, int y0,
                                int y1, int groups, bool wide,
                                OutlineScratch& scratch) const
{
    const size_t plane = tile.plane, stride = size_t(tile.stride),
                 tile_rows = plane / stride, rows = size_t(y1 - y0);
    // Positions from the tile's middle, so the plane offsets stay near the
    // size of the tile rather than of the scene.
    const size_t middle = tile_rows / 2 * stride + stride / 2;
    glm::vec3 origin(tile.field(F::Px)[middle], tile.field(F::Py)[middle],
                     tile.field(F::Pz)[middle]);
    if (!std::isfinite(origin.x + origin.y + origin.z))
        origin = glm::vec3(0.0f);
    size_t padded = 0;
    const float* offset = derive_planes(tile, origin, scratch.derived, padded);
    const float* inputs[] = {tile.field(F::Px),
                             tile.field(F::Py),
                             tile.field(F::Pz),
                             tile.field(F::Nx),
                             tile.field(F::Ny),
                             tile.field(F::Nz),
                             offset,
                             offset + padded,
                             offset + 2 * padded,
                             tile.field(F::Facing)};
    // Each stat's values for the rows' groups, in fours.
    const size_t in_fours = (rows * size_t(groups) + 3) / 4 * 4;
    // Most centres' lines are no wider than at the near depth: over their
    // smaller window more groups are quiet, and the wide window is needed
    // only where a line is wide.
    const bool short_windows = m_short_reach < margin;
    scratch.stat_stride = in_fours;
    scratch.origin = origin;
    if (short_windows) {
        window_stats(tile, m_short_reach, margin - m_short_reach, rows, groups,
                     inputs, in_fours, scratch, scratch.extremes_short);
        quiet_bounds(origin, in_fours, scratch.extremes_short,
                     scratch.quiet_short);
    }
    if (wide || !short_windows) {
        window_stats(tile, margin, 0, rows, groups, inputs, in_fours, scratch,
                     scratch.extremes);
        quiet_bounds(origin, in_fours, scratch.extremes, scratch.quiet);
    }
}

vbool4 OutlineState::quiet_centres(const SampleTile& tile,
                                   const size_t centre[4], bool contiguous,
                                   const CentreSetups& setups,
                                   const QuietBelow& quiet) const
{
    const auto stat = [](const QuietWindow& window, Stat k) {
        return window.stats ? window.stats[size_t(k) * window.stride]
                            : std::numeric_limits<float>::infinity();
    };
    // The group's bound first: most groups are quiet by it alone.
    const vfloat4 below =
        OIIO::simd::select(setups.wide, vfloat4(quiet.any_width.below),
                           vfloat4(quiet.not_wide.below));
    vbool4 quiet_lanes = below < setups.lo;
    // An inner contour also needs a tap facing the camera more than its
    // centre by more than contour_jump_lo, across a step of more than
    // contour_gap_lo of the line's start.
    if (m_contours && OIIO::simd::any(quiet_lanes & !setups.empty)) {
        const vfloat4 facing_top = OIIO::simd::select(
            setups.wide, vfloat4(stat(quiet.any_width, FacingHi)),
            vfloat4(stat(quiet.not_wide, FacingHi)));
        quiet_lanes &= (facing_top - tile.four(F::Facing, centre, contiguous) <=
                        vfloat4(contour_jump_lo)) |
                       (below < vfloat4(contour_gap_lo) * setups.lo);
    }
    quiet_lanes |= setups.empty;
    const vbool4 open = !quiet_lanes;
    if (OIIO::simd::none(open))
        return quiet_lanes;
    // The wide window covers a narrow line's taps too.
    const QuietWindow& window =
        OIIO::simd::any(open & setups.wide) ? quiet.any_width : quiet.not_wide;
    if (!window.stats || stat(window, InksHi) != 0.0f)
        return quiet_lanes;
    return quiet_lanes | (open & quiet_by_centre(tile, centre, contiguous,
                                                 setups, window, quiet.origin));
}

vbool4 OutlineState::quiet_by_centre(const SampleTile& tile,
                                     const size_t centre[4], bool contiguous,
                                     const CentreSetups& setups,
                                     const QuietWindow& window,
                                     const glm::vec3& origin) const
{
    using OIIO::simd::abs;
    using OIIO::simd::max;
    using OIIO::simd::min;
    const bool plane_metric = m_p.metric == EdgeMetric::Plane && m_has_normal;
    const bool creases = m_has_normal && m_p.normal_weight > 0;
    const auto v = [&](Stat k) {
        return vfloat4(window.stats[size_t(k) * window.stride]);
    };
    const auto load = [&](F f) { return tile.four(f, centre, contiguous); };
    const WindowSpan span = window_span(v, origin);
    const vfloat4 ncx = load(F::Nx), ncy = load(F::Ny), ncz = load(F::Nz);
    // n_c . n_q over the window's normals, axis by axis.
    const auto dot_range = [&](const vfloat4& x, const vfloat4& y,
                               const vfloat4& z, vfloat4& lo, vfloat4& hi) {
        const vfloat4 x0 = x * v(NxLo), x1 = x * v(NxHi), y0 = y * v(NyLo),
                      y1 = y * v(NyHi), z0 = z * v(NzLo), z1 = z * v(NzHi);
        lo = min(x0, x1) + min(y0, y1) + min(z0, z1);
        hi = max(x0, x1) + max(y0, y1) + max(z0, z1);
    };
    vbool4 quiet = vbool4::True();
    if (creases) {
        vfloat4 lo, hi;
        dot_range(ncx, ncy, ncz, lo, hi);
        quiet &= lo > crease_start(m_cos_min_crease, span);
    }
    // Each axis's farthest tap from the centre.
    const vfloat4 pcx = load(F::Px), pcy = load(F::Py), pcz = load(F::Pz);
    const vfloat4 mx = max(v(PxHi) - pcx, pcx - v(PxLo)),
                  my = max(v(PyHi) - pcy, pcy - v(PyLo)),
                  mz = max(v(PzHi) - pcz, pcz - v(PzLo));
    const vfloat4 distance = norm3(mx, my, mz);
    vfloat4 bound = distance;
    if (plane_metric) {
        // Off the centre's tangent plane, and off each tap's: its offset
        // (P_q - origin) . n_q less (P_c - origin) . n_q.
        const vfloat4 off_centre =
            abs(ncx) * mx + abs(ncy) * my + abs(ncz) * mz;
        vfloat4 lo, hi;
        dot_range(pcx - vfloat4(origin.x), pcy - vfloat4(origin.y),
                  pcz - vfloat4(origin.z), lo, hi);
        const vfloat4 off_tap = min(distance * span.longest_normal,
                                    max(v(OffsetHi) - lo, hi - v(OffsetLo)));
        bound = max(off_centre, off_tap);
    }
    const vfloat4 limit = with_rounding_room(bound, span);
    quiet &= limit < setups.lo;
    if (m_contours)
        quiet &= (v(FacingHi) - load(F::Facing) <= vfloat4(contour_jump_lo)) |
                 (limit < vfloat4(contour_gap_lo) * setups.lo);
    return quiet;
}

} // namespace comicpass::outline
