// comicpass: the outline's tile: every input the taps read, gathered once
// into one plane per field, and each centre's thresholds and reach.
#include "passes/outline/outline_state.h"

#include <algorithm>
#include <cmath>

#include "util/simd4.h"

namespace comicpass::outline {

void OutlineState::gather(const GBuffer& gb, const Region& area,
                          SampleTile& tile) const
{
    const Region& dw = gb.data_window();
    tile.source = &gb;
    tile.x0 = area.xbegin;
    tile.y0 = area.ybegin;
    tile.stride = area.width();
    tile.plane = size_t(area.width()) * size_t(area.height());
    // Room for reading the last plane four values at a time.
    tile.values.resize(SampleTile::fields * tile.plane + 3);
    // The data window's column (from its first) each tile column reads.
    tile.columns.resize(size_t(area.width()));
    for (int x = area.xbegin; x < area.xend; ++x)
        tile.columns[size_t(x - area.xbegin)] =
            std::clamp(x, dw.xbegin, dw.xend - 1) - dw.xbegin;
    const bool half_normals = m_has_normal && gb.plane(Role::Normal).half;
    const bool has_alpha = gb.has(Role::Alpha);
    float* v = tile.values.data();
    const size_t n = tile.plane;
    size_t i = 0;
    for (int y = area.ybegin; y < area.yend; ++y) {
        const int sy = std::clamp(y, dw.ybegin, dw.yend - 1);
        const auto row = [&](bool has, Role role) {
            return has ? gb.at(role, dw.xbegin, sy) : nullptr;
        };
        const float* position_row = row(!m_rebuild, Role::Position);
        const float* depth_row = row(m_has_depth, Role::Depth);
        const float* normal_row =
            row(m_has_normal && !half_normals, Role::Normal);
        const Imath::half* half_normal_row =
            half_normals ? gb.half_at(Role::Normal, dw.xbegin, sy) : nullptr;
        const float* object_row = row(m_has_object, Role::ObjectId);
        const float* material_row = row(m_has_material, Role::MaterialId);
        const float* alpha_row = row(has_alpha, Role::Alpha);
        for (int x = area.xbegin; x < area.xend; ++x, ++i) {
            const size_t c = size_t(tile.columns[size_t(x - area.xbegin)]);
            const glm::vec3 p = position_row
                                    ? glm::make_vec3(position_row + 3 * c)
                                    : position(gb, dw.xbegin + int(c), sy);
            glm::vec3 nrm(0.0f);
            if (half_normal_row)
                nrm = {float(half_normal_row[3 * c]),
                       float(half_normal_row[3 * c + 1]),
                       float(half_normal_row[3 * c + 2])};
            else if (normal_row)
                nrm = glm::make_vec3(normal_row + 3 * c);
            const float depth = depth_row ? depth_row[c] : 0.0f;
            const bool background =
                BackgroundTest::of(alpha_row ? alpha_row + c : nullptr,
                                   depth_row ? depth_row + c : nullptr);
            v[SampleTile::Px * n + i] = p.x;
            v[SampleTile::Py * n + i] = p.y;
            v[SampleTile::Pz * n + i] = p.z;
            v[SampleTile::Depth * n + i] = depth;
            v[SampleTile::Nx * n + i] = nrm.x;
            v[SampleTile::Ny * n + i] = nrm.y;
            v[SampleTile::Nz * n + i] = nrm.z;
            v[SampleTile::Object * n + i] = object_row ? object_row[c] : 0.0f;
            v[SampleTile::Material * n + i] =
                material_row ? material_row[c] : 0.0f;
            v[SampleTile::Background * n + i] = background ? 1.0f : 0.0f;
        }
    }
    gather_facing(tile);
}

void OutlineState::gather_facing(SampleTile& tile) const
{
    using F = SampleTile::Field;
    float* out = tile.values.data() + size_t(F::Facing) * tile.plane;
    if (!m_contours) {
        std::fill_n(out, tile.plane, 0.0f);
        return;
    }
    const float *px = tile.field(F::Px), *py = tile.field(F::Py),
                *pz = tile.field(F::Pz), *nx = tile.field(F::Nx),
                *ny = tile.field(F::Ny), *nz = tile.field(F::Nz);
    const vfloat4 ex(m_eye.x), ey(m_eye.y), ez(m_eye.z);
    // Fours past the plane's end read the next plane and write the room
    // after the last (Facing is the last field).
    for (size_t i = 0; i < tile.plane; i += 4) {
        const vfloat4 vx = ex - vfloat4(px + i), vy = ey - vfloat4(py + i),
                      vz = ez - vfloat4(pz + i);
        const vfloat4 a(nx + i), b(ny + i), c(nz + i);
        const vfloat4 lengths = OIIO::simd::sqrt(vx * vx + vy * vy + vz * vz) *
                                OIIO::simd::sqrt(a * a + b * b + c * c);
        OIIO::simd::select(lengths > vfloat4::Zero(),
                           (vx * a + vy * b + vz * c) / lengths, vfloat4::One())
            .store(out + i);
    }
}

float OutlineState::light_weight(const SampleTile& tile, size_t centre) const
{
    if (!m_light_weighted || tile.field(SampleTile::Background)[centre] != 0.0f)
        return 1.0f;
    const Region& dw = tile.source->data_window();
    const size_t stride = size_t(tile.stride);
    const int x = tile.columns[centre % stride] + dw.xbegin;
    const int y =
        std::clamp(tile.y0 + int(centre / stride), dw.ybegin, dw.yend - 1);
    return light_width_factor(m_light.diffuse(*tile.source, x, y),
                              m_p.light_weight);
}

OutlineState::CentreSetups OutlineState::centre_setups(const SampleTile& tile,
                                                       const size_t centre[4],
                                                       bool contiguous,
                                                       int lanes) const
{
    const auto load = [&](SampleTile::Field f) {
        return tile.four(f, centre, contiguous);
    };
    const vfloat4 zero = vfloat4::Zero();
    const bool near_side = m_p.side == LineSide::Near && m_has_depth;
    const vbool4 c_bg = load(SampleTile::Background) != zero;
    // On the near side only, the background never carries a line: the
    // silhouette is drawn inside the object.
    vbool4 empty = OIIO::simd::vint4(lanes) <= OIIO::simd::vint4(0, 1, 2, 3);
    if (near_side)
        empty |= c_bg;
    const vfloat4 dc = load(SampleTile::Depth), near(m_units.near);
    const bool adaptive = m_p.depth_adaptive && m_has_depth;
    // centre_reach()'s widening nearer than `near` (a depth that is not a
    // number is taken as wide).
    const vbool4 wide =
        adaptive ? (!empty) & (!c_bg) & (!(dc >= near)) : vbool4::False();
    vfloat4 lo, hi;
    if (m_relative_gaps) {
        // A fraction of the depth at every depth: the ratio is the same in
        // any scene unit. (A background centre only meets silhouettes.)
        const vfloat4 depth = OIIO::simd::select(c_bg, near, dc);
        lo = vfloat4(m_p.min_gap) * depth;
        hi = vfloat4(m_p.max_gap) * depth;
    } else {
        // Depth-adaptive thresholds grow with depth, like the size of a
        // pixel on the surface (std::clamp's comparisons).
        const vfloat4 far(m_units.far);
        const vfloat4 scale =
            adaptive ? OIIO::simd::select(
                           c_bg, vfloat4::One(),
                           OIIO::simd::select(
                               dc < near, near,
                               OIIO::simd::select(far < dc, far, dc)) /
                               near)
                     : vfloat4::One();
        lo = vfloat4(m_units.min_distance) * scale;
        hi = vfloat4(m_units.max_distance) * scale;
    }
    return {empty, wide, OIIO::simd::select(empty, zero, lo),
            OIIO::simd::select(empty, zero, hi)};
}

bool OutlineState::has_wide_lines(const SampleTile& tile, int x0, int x1,
                                  int y0, int y1) const
{
    if (!m_p.depth_adaptive || !m_has_depth)
        return false;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; x += 4) {
            const size_t centre[4] = {tile.index(x, y)};
            if (OIIO::simd::any(
                    centre_setups(tile, centre, true, std::min(4, x1 - x))
                        .wide))
                return true;
        }
    return false;
}

float OutlineState::centre_reach(const SampleTile& tile, size_t centre) const
{
    const float light = light_weight(tile, centre);
    if (!m_p.depth_adaptive)
        return m_p.radius * light;
    const bool c_bg = tile.field(SampleTile::Background)[centre] != 0.0f;
    const float dc = tile.field(SampleTile::Depth)[centre];
    float width = 1.0f;
    if (m_has_depth && !c_bg) {
        // Width falls off with log depth from 1 at `near` to far_width at
        // `far`, and grows (up to 2x) nearer than `near`.
        if (dc < m_units.near) {
            width = std::min(m_max_width_factor, std::sqrt(m_units.near / dc));
        } else if (m_units.far > m_units.near) {
            float t = std::clamp(
                std::log(dc / m_units.near) / m_log_depth_range, 0.0f, 1.0f);
            width = std::pow(std::max(m_p.far_width, 1e-3f), t);
        }
    }
    return std::max(m_p.radius * width * light,
                    std::min(m_p.min_radius, m_p.radius));
}

} // namespace comicpass::outline
