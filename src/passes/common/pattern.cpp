// comicpass: pattern coordinate fields.
#include "passes/common/pattern.h"
#include "gbuffer/background.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "util/simd4.h"

namespace comicpass {

namespace {

// Which of a pixel's four neighbours are on its surface (not background,
// the same object, in the data window), so derivatives never straddle a
// silhouette or a UV island of another object: same[axis][0] the next one along
// x (axis 0) or y (1), [1] the one before. Found once for every derivative at
// the pixel.
struct SurfaceNeighbours {
    bool same[2][2];
    SurfaceNeighbours(const GBuffer& gb, const BackgroundTest& bg, int x, int y)
    {
        const Region& dw = gb.data_window();
        // The centre's own test once, not once a neighbour.
        if (bg(x, y)) {
            for (auto& axis : same)
                axis[0] = axis[1] = false;
            return;
        }
        const bool ids = gb.has(Role::ObjectId);
        const float id = ids ? *gb.at(Role::ObjectId, x, y) : 0.0f;
        for (int axis = 0; axis < 2; ++axis)
            for (int i = 0; i < 2; ++i) {
                const int dir = i == 0 ? 1 : -1;
                const int nx = x + (axis == 0 ? dir : 0),
                          ny = y + (axis == 1 ? dir : 0);
                same[axis][i] = nx >= dw.xbegin && nx < dw.xend &&
                                ny >= dw.ybegin && ny < dw.yend &&
                                !bg(nx, ny) &&
                                (!ids || *gb.at(Role::ObjectId, nx, ny) == id);
            }
    }
};

// The change of `role`'s first N components one pixel along `axis`, from
// neighbours on the same surface: the central difference, or the smaller
// one-sided one where the two disagree by over 2x, so a UV seam or an edge
// on one side does not blow up the footprint.
template <int N>
glm::vec<N, float> surface_derivative(const GBuffer& gb,
                                      const SurfaceNeighbours& neighbours,
                                      Role role, int x, int y, int axis)
{
    using V = glm::vec<N, float>;
    const auto value = [&](int px, int py) {
        const float* v = gb.at(role, px, py);
        V out;
        for (int k = 0; k < N; ++k)
            out[k] = v[k];
        return out;
    };
    const V c = value(x, y);
    V side[2]{V(0.0f), V(0.0f)};
    float len[2]{INFINITY, INFINITY};
    for (int i = 0; i < 2; ++i) {
        if (!neighbours.same[axis][i])
            continue;
        const int dir = i == 0 ? 1 : -1;
        int nx = x + (axis == 0 ? dir : 0), ny = y + (axis == 1 ? dir : 0);
        side[i] = (value(nx, ny) - c) * float(dir);
        len[i] = 0.0f;
        for (int k = 0; k < N; ++k)
            len[i] += std::abs(side[i][k]);
    }
    // Central where both sides agree (half the noise of one side, and no
    // switching between them from pixel to pixel), else the smaller.
    if (std::max(len[0], len[1]) <= 2.0f * std::min(len[0], len[1]))
        return 0.5f * (side[0] + side[1]);
    return len[0] <= len[1] ? side[0] : side[1];
}

// The stretches of a map from pixels (its columns: the change along x and
// along y): its singular values, the least and the most the map moves per
// pixel in any direction.
struct Stretch {
    float least, most;
};
// The squared stretches are half_sum -+ root.
template <int N>
std::pair<float, float> stretch_terms(const glm::vec<N, float>& dx,
                                      const glm::vec<N, float>& dy)
{
    const float a = glm::dot(dx, dx), b = glm::dot(dx, dy),
                c = glm::dot(dy, dy);
    return {0.5f * (a + c),
            std::sqrt(std::max(0.0f, 0.25f * (a - c) * (a - c) + b * b))};
}
template <int N>
Stretch stretch_of(const glm::vec<N, float>& dx, const glm::vec<N, float>& dy)
{
    const auto [half_sum, root] = stretch_terms(dx, dy);
    return {std::sqrt(std::max(0.0f, half_sum - root)),
            std::sqrt(half_sum + root)};
}
template <int N>
float least_stretch(const glm::vec<N, float>& dx, const glm::vec<N, float>& dy)
{
    const auto [half_sum, root] = stretch_terms(dx, dy);
    return std::sqrt(std::max(0.0f, half_sum - root));
}

// Periods of a density-1 UV pattern per pixel, for its octave level: the
// geometric mean of its stretches (the square root of the UV's pixel
// area), so a surface seen at a grazing angle is hatched between its two
// foreshortenings. A renderer's UV pass is sampled like its colour, and
// its derivatives are noisy: the UV's least stretch is steadier than the
// area from frame to frame, so the foreshortening comes from the position
// pass where there is one, which is smooth (Blender orbit: temporal error
// 0.0117 against 0.0122 from the UV's area).
float uv_per_pixel(const GBuffer& gb, const SurfaceNeighbours& neighbours,
                   const glm::mat2& uv_jacobian, int x, int y)
{
    const auto area = [&] {
        return std::sqrt(std::abs(glm::determinant(uv_jacobian)));
    };
    if (!gb.has(Role::Position))
        return area();
    const Stretch surface = stretch_of(
        surface_derivative<3>(gb, neighbours, Role::Position, x, y, 0),
        surface_derivative<3>(gb, neighbours, Role::Position, x, y, 1));
    if (!(surface.least > 0.0f) || !std::isfinite(surface.most))
        return area();
    return least_stretch(uv_jacobian[0], uv_jacobian[1]) *
           std::sqrt(surface.most / surface.least);
}

// 2^k, exactly: the float's exponent field where it is a normal number.
float power_of_two(int k)
{
    if (k < -126 || k > 127)
        return std::ldexp(1.0f, k);
    const uint32_t bits = uint32_t(k + 127) << 23;
    float value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
}

// Four pixels' SurfaceNeighbours and surface_derivative(), lane by lane
// the same operations. A pixel's surface key is NaN on background (equal
// to nothing) and its object ID (0 without IDs) elsewhere, so a neighbour
// is on the centre's surface where the keys are equal.
template <size_t N> using Lanes = std::array<vfloat4, N>;

template <size_t N>
Lanes<N> surface_derivative4(const Lanes<N>& centre, const Lanes<N>& next,
                             const Lanes<N>& prev, const vbool4& next_same,
                             const vbool4& prev_same)
{
    using OIIO::simd::select;
    const vfloat4 zero = vfloat4::Zero(), infinite(INFINITY);
    Lanes<N> side_next, side_prev;
    vfloat4 len_next = zero, len_prev = zero;
    for (size_t k = 0; k < N; ++k) {
        side_next[k] = (next[k] - centre[k]) * vfloat4(1.0f);
        side_prev[k] = (prev[k] - centre[k]) * vfloat4(-1.0f);
        len_next = len_next + OIIO::simd::abs(side_next[k]);
        len_prev = len_prev + OIIO::simd::abs(side_prev[k]);
    }
    len_next = select(next_same, len_next, infinite);
    len_prev = select(prev_same, len_prev, infinite);
    const vbool4 central = max4(len_next, len_prev) <=
                           vfloat4(2.0f) * OIIO::simd::min(len_prev, len_next);
    const vbool4 next_smaller = len_next <= len_prev;
    Lanes<N> out;
    for (size_t k = 0; k < N; ++k) {
        const vfloat4 a = select(next_same, side_next[k], zero),
                      b = select(prev_same, side_prev[k], zero);
        out[k] = select(central, vfloat4(0.5f) * (a + b),
                        select(next_smaller, a, b));
    }
    return out;
}

// A float role's first N components at x0 .. x0 + 3 of row py, where the
// data window holds them (lanes outside it are never on the surface, so
// what they load is not used).
template <size_t N>
Lanes<N> load_lanes(const GBuffer& gb, Role role, int x0, int py)
{
    const Region& dw = gb.data_window();
    py = std::clamp(py, dw.ybegin, dw.yend - 1);
    float lanes[N][4];
    for (int l = 0; l < 4; ++l) {
        const float* v =
            gb.at(role, std::clamp(x0 + l, dw.xbegin, dw.xend - 1), py);
        for (size_t k = 0; k < N; ++k)
            lanes[k][l] = v[k];
    }
    Lanes<N> out;
    for (size_t k = 0; k < N; ++k)
        out[k] = vfloat4(lanes[k]);
    return out;
}

// A role's change along x and along y at four pixels, from the neighbours
// on their surfaces (`neighbours`).
template <size_t N>
std::pair<Lanes<N>, Lanes<N>>
surface_derivatives4(const GBuffer& gb, Role role, int x, int y,
                     const PatternField::Neighbours4& neighbours,
                     const Lanes<N>& centre)
{
    return {surface_derivative4<N>(centre, load_lanes<N>(gb, role, x + 1, y),
                                   load_lanes<N>(gb, role, x - 1, y),
                                   neighbours.right, neighbours.left),
            surface_derivative4<N>(centre, load_lanes<N>(gb, role, x, y + 1),
                                   load_lanes<N>(gb, role, x, y - 1),
                                   neighbours.below, neighbours.above)};
}

template <size_t N> vfloat4 dot4(const Lanes<N>& a, const Lanes<N>& b)
{
    vfloat4 sum = a[0] * b[0];
    for (size_t k = 1; k < N; ++k)
        sum = sum + a[k] * b[k];
    return sum;
}

// stretch_terms() of four maps.
template <size_t N>
std::pair<vfloat4, vfloat4> stretch_terms4(const Lanes<N>& dx,
                                           const Lanes<N>& dy)
{
    const vfloat4 a = dot4(dx, dx), b = dot4(dx, dy), c = dot4(dy, dy);
    return {vfloat4(0.5f) * (a + c),
            OIIO::simd::sqrt(max4(vfloat4::Zero(),
                                  vfloat4(0.25f) * (a - c) * (a - c) + b * b))};
}

} // namespace

bool PatternField::four_at_a_time(const GBuffer& gb) const
{
    const RolePlane &uv = gb.plane(Role::Uv),
                    &position = gb.plane(Role::Position);
    const bool uvs =
        !m_on_positions && !uv.empty() && !uv.half && uv.channels == 2;
    return m_space == PatternSpace::Object && (uvs || m_on_positions) &&
           !position.empty() && !position.half && position.channels == 3;
}

void PatternField::at_run(const GBuffer& gb, int x, int y, int n,
                          std::array<PatternBlend, 4>& out) const
{
    if (n < 4 || !four_at_a_time(gb)) {
        for (int l = 0; l < n; ++l)
            out[size_t(l)] = at(gb, x + l, y);
        return;
    }
    const PatternOctaves4 o = octaves_four(gb, x, y);
    for (int l = 0; l < 4; ++l) {
        PatternBlend& blend = out[size_t(l)];
        blend.count = 0;
        const float coarse = o.coarse[l], t = o.fine[l];
        for (int a = 0; a < o.count; ++a) {
            const PatternOctaves4::Layout& layout = o.layouts[size_t(a)];
            const float weight = layout.weight[l];
            if (!(weight > 0.0f))
                continue;
            const PatternSample base{
                glm::vec2(layout.s[l], layout.t[l]),
                glm::mat2(glm::vec2(layout.ds_dx[l], layout.dt_dx[l]),
                          glm::vec2(layout.ds_dy[l], layout.dt_dy[l]))};
            // add_octaves() with the octave found.
            blend.add({base.st * coarse, base.jacobian * coarse},
                      weight * (1.0f - t));
            blend.add(
                {base.st * (2.0f * coarse), base.jacobian * (2.0f * coarse)},
                weight * t);
        }
    }
}

PatternOctaves4 PatternField::octaves_four(const GBuffer& gb, int x,
                                           int y) const
{
    using OIIO::simd::select;
    const Region& dw = gb.data_window();
    const BackgroundTest bg(gb);
    const bool ids = gb.has(Role::ObjectId);
    const auto key = [&](int px, int py) {
        if (px < dw.xbegin || px >= dw.xend || py < dw.ybegin ||
            py >= dw.yend || bg(px, py))
            return std::numeric_limits<float>::quiet_NaN();
        return ids ? *gb.at(Role::ObjectId, px, py) : 0.0f;
    };
    const auto keys = [&](int x0, int py) {
        return vfloat4(key(x0, py), key(x0 + 1, py), key(x0 + 2, py),
                       key(x0 + 3, py));
    };
    const vfloat4 centre = keys(x, y);
    const Neighbours4 neighbours{
        keys(x + 1, y) == centre, keys(x - 1, y) == centre,
        keys(x, y + 1) == centre, keys(x, y - 1) == centre};
    const Lanes<3> p = load_lanes<3>(gb, Role::Position, x, y);
    const auto [p_dx, p_dy] =
        surface_derivatives4<3>(gb, Role::Position, x, y, neighbours, p);
    PatternOctaves4 o;
    const vfloat4 per_pixel =
        m_on_positions ? projections_four(gb, x, y, p, p_dx, p_dy, o)
                       : uv_layout_four(gb, x, y, p_dx, p_dy, neighbours, o);
    for (int l = 0; l < 4; ++l) {
        const auto [coarse, t] = octave(per_pixel[l]);
        o.coarse[l] = coarse;
        o.fine[l] = t;
    }
    return o;
}

vfloat4 PatternField::uv_layout_four(const GBuffer& gb, int x, int y,
                                     const Lanes3& p_dx, const Lanes3& p_dy,
                                     const Neighbours4& neighbours,
                                     PatternOctaves4& o) const
{
    using OIIO::simd::select;
    const Lanes<2> uv = load_lanes<2>(gb, Role::Uv, x, y);
    const auto [uv_dx, uv_dy] =
        surface_derivatives4<2>(gb, Role::Uv, x, y, neighbours, uv);
    // uv_per_pixel(), four at a time.
    const auto [p_half, p_root] = stretch_terms4(p_dx, p_dy);
    const vfloat4 least =
                      OIIO::simd::sqrt(max4(vfloat4::Zero(), p_half - p_root)),
                  most = OIIO::simd::sqrt(p_half + p_root);
    const vbool4 usable = (least > vfloat4::Zero()) &
                          ((most - most) == vfloat4::Zero()); // finite
    const vfloat4 area = OIIO::simd::sqrt(
        OIIO::simd::abs(uv_dx[0] * uv_dy[1] - uv_dy[0] * uv_dx[1]));
    const auto [uv_half, uv_root] = stretch_terms4(uv_dx, uv_dy);
    const vfloat4 uv_least =
        OIIO::simd::sqrt(max4(vfloat4::Zero(), uv_half - uv_root));
    o.layouts[0] = {uv[0],    uv[1],    uv_dx[0],      uv_dx[1],
                    uv_dy[0], uv_dy[1], vfloat4::One()};
    o.count = 1;
    return select(usable, uv_least * OIIO::simd::sqrt(most / least), area);
}

vfloat4 PatternField::projections_four(const GBuffer& gb, int x, int y,
                                       const Lanes3& p, const Lanes3& dx,
                                       const Lanes3& dy,
                                       PatternOctaves4& o) const
{
    using OIIO::simd::select;
    // at()'s planar projections, four at a time.
    const auto cross = [](const Lanes<3>& a, const Lanes<3>& b) {
        return Lanes<3>{a[1] * b[2] - b[1] * a[2], a[2] * b[0] - b[2] * a[0],
                        a[0] * b[1] - b[0] * a[1]};
    };
    Lanes<3> n;
    if (gb.has(Role::Normal)) {
        float lanes[3][4];
        for (int l = 0; l < 4; ++l) {
            const glm::vec3 v = gb.vec3(Role::Normal, x + l, y);
            for (int k = 0; k < 3; ++k)
                lanes[k][l] = v[k];
        }
        n = {vfloat4(lanes[0]), vfloat4(lanes[1]), vfloat4(lanes[2])};
    } else {
        n = cross(dx, dy);
    }
    Lanes<3> w;
    for (size_t k = 0; k < 3; ++k) {
        const vfloat4 n2 = n[k] * n[k];
        w[k] = n2 * n2;
    }
    const vfloat4 sum = w[0] + w[1] + w[2];
    const vbool4 normalised =
        (sum > vfloat4::Zero()) & ((sum - sum) == vfloat4::Zero());
    const vfloat4 least(0.02f);
    vfloat4 kept = vfloat4::Zero();
    for (size_t k = 0; k < 3; ++k) {
        w[k] = select(normalised, w[k] / sum, vfloat4(k == 2 ? 1.0f : 0.0f));
        kept = kept + select(w[k] >= least, w[k], vfloat4::Zero());
    }
    o.count = 0;
    for (size_t a = 0; a < 3; ++a) {
        const vbool4 used = !(w[a] < least);
        if (!OIIO::simd::any(used))
            continue;
        const size_t b = (a + 1) % 3, c = (a + 2) % 3;
        o.layouts[size_t(o.count++)] = {
            p[b],
            p[c],
            dx[b],
            dx[c],
            dy[b],
            dy[c],
            select(used, w[a] / kept, vfloat4::Zero())};
    }
    const Lanes<3> area = cross(dx, dy);
    return OIIO::simd::sqrt(OIIO::simd::sqrt(dot4(area, area)));
}

std::vector<RoleUse> PatternField::optional_roles(PatternSpace space)
{
    std::vector<RoleUse> roles = {{Role::Uv, Storage::Float, false}};
    if (space == PatternSpace::Object) {
        roles.push_back({Role::Position, Storage::Float, false});
        roles.push_back({Role::Normal, Storage::Half, false});
    }
    return roles;
}

void PatternField::prepare(const GBufferSurvey& survey, PatternSpace space,
                           float density, float pitch,
                           const std::string& setting,
                           const WarningSink& warnings)
{
    const GBuffer& header = survey.header();
    m_density = density;
    m_pitch = std::max(pitch, 1e-3f);
    m_space = space;
    m_on_positions = false;
    if (space == PatternSpace::Screen || header.has(Role::Uv))
        return;
    if (space == PatternSpace::Object && header.has(Role::Position)) {
        m_on_positions = true;
        warnings.warn(header.source,
                      setting +
                          "=object: the file has no UV pass; laying the "
                          "pattern on the position pass instead (planar "
                          "projections blended by the normal), which sticks "
                          "to the surface while the objects do not move");
        return;
    }
    warnings.warn(header.source,
                  setting + "=" +
                      (space == PatternSpace::Uv ? "uv needs a UV pass"
                                                 : "object needs a UV or "
                                                   "position pass") +
                      ", which the file lacks; laying the pattern out in "
                      "screen space instead");
    m_space = PatternSpace::Screen;
}

std::pair<float, float> PatternField::octave(float per_pixel) const
{
    // The density that makes `per_pixel` periods of the density-1 pattern
    // 1/pitch is 2^L. Octaves floor(L) and floor(L) + 1, the finer fading
    // in as L grows: each is fixed to the surface, and their blend has a
    // pitch within a few per cent of m_pitch.
    if (!(per_pixel > 1e-20f) || !std::isfinite(per_pixel))
        per_pixel = 1.0f / m_pitch; // no derivative (a 1-pixel object)
    const float level = -std::log2(m_pitch * per_pixel);
    const float k = std::floor(level);
    return {power_of_two(int(k)), level - k};
}

void PatternField::add_octaves(PatternBlend& blend, const PatternSample& base,
                               float per_pixel, float weight) const
{
    const auto [coarse, t] = octave(per_pixel);
    blend.add({base.st * coarse, base.jacobian * coarse}, weight * (1.0f - t));
    blend.add({base.st * (2.0f * coarse), base.jacobian * (2.0f * coarse)},
              weight * t);
}

PatternBlend PatternField::at(const GBuffer& gb, int x, int y) const
{
    PatternBlend blend;
    if (m_space == PatternSpace::Screen) {
        float k = 1.0f / m_pitch;
        blend.add({glm::vec2(x + 0.5f, y + 0.5f) * k, glm::mat2(k, 0, 0, k)},
                  1.0f);
        return blend;
    }
    const SurfaceNeighbours neighbours(gb, BackgroundTest(gb), x, y);
    if (!m_on_positions) {
        const float* uv = gb.at(Role::Uv, x, y);
        const PatternSample base{
            glm::vec2(uv[0], uv[1]),
            glm::mat2(
                surface_derivative<2>(gb, neighbours, Role::Uv, x, y, 0),
                surface_derivative<2>(gb, neighbours, Role::Uv, x, y, 1))};
        if (m_space == PatternSpace::Uv)
            blend.add({base.st * m_density, base.jacobian * m_density}, 1.0f);
        else
            add_octaves(blend, base,
                        uv_per_pixel(gb, neighbours, base.jacobian, x, y),
                        1.0f);
        return blend;
    }
    // Planar projections of the position along each axis, weighted by how
    // squarely the surface faces it (sharpened, so mostly one at a time).
    const glm::vec3 p = gb.vec3(Role::Position, x, y);
    const glm::vec3 dx = surface_derivative<3>(gb, neighbours, Role::Position,
                                               x, y, 0),
                    dy = surface_derivative<3>(gb, neighbours, Role::Position,
                                               x, y, 1);
    glm::vec3 n =
        gb.has(Role::Normal) ? gb.vec3(Role::Normal, x, y) : glm::cross(dx, dy);
    const glm::vec3 n2 = n * n;
    glm::vec3 w = n2 * n2; // |n|^4, without three calls of pow

    const float sum = w.x + w.y + w.z;
    w = sum > 0.0f && std::isfinite(sum) ? w / sum : glm::vec3(0, 0, 1);
    float kept = 0.0f;
    for (int a = 0; a < 3; ++a)
        kept += w[a] >= 0.02f ? w[a] : 0.0f;
    // One level for every projection, from the surface's own pixel area
    // (which a projection would foreshorten): the position pass is smooth
    // enough for it, and it holds the pitch of a floor seen at a grazing
    // angle (Blender dolly: pitch ratio 1.05, against 1.21 from the least
    // stretch).
    const float per_pixel = std::sqrt(glm::length(glm::cross(dx, dy)));
    for (int a = 0; a < 3; ++a) {
        if (w[a] < 0.02f)
            continue;
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        add_octaves(blend,
                    {glm::vec2(p[b], p[c]), glm::mat2(glm::vec2(dx[b], dx[c]),
                                                      glm::vec2(dy[b], dy[c]))},
                    per_pixel, w[a] / kept);
    }
    return blend;
}

} // namespace comicpass
