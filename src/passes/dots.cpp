// comicpass: the dots pass. Paper section IV: specular light shown as dots
// on a repeated UV grid, only where the surface is above the darkness
// threshold. On top of the paper: the specular light is read at each dot's
// cell centre, so a dot is whole or absent (the paper's proposed fix); dot
// area can follow the tone; antialiased edges; UV, screen or object space;
// and a CMYK print halftone of the whole frame.
#include <array>
#include <cmath>

#include <comicpass/color.h>
#include <comicpass/error.h>

#include "pass_util.h"
#include "passes.h"
#include "shade.h"

namespace comicpass {

namespace {

enum class DotMode { Fixed, Tone };
enum class Halftone { Off, Cmyk };

struct DotsParams {
    PatternSpace space;
    float density, pitch;
    float radius;
    DotMode mode;
    float spec_threshold, gain;
    glm::vec3 color;
    bool antialias;
    Halftone halftone;
    glm::vec4 screen_angles;
    float black;
};

const ParamTable<DotsParams>&
dots_table()
{
    using P = DotsParams;
    static const ParamTable<P> table
        = ParamTable<P>("dots")
              .choice(&P::space, "space", PatternSpace::Object,
                      { "uv", "screen", "object" },
                      "dot grid layout, as for shade.space")
              .real(&P::density, "density", 80.0f, 0.01f, 100000.0f,
                    "uv space: grid repeats per UV unit")
              .real(&P::pitch, "pitch", 5.0f, 1.0f, 1000.0f,
                    "screen and object spaces (and the halftone): pixels per "
                    "grid cell")
              .real(&P::radius, "radius", 0.35f, 0.0f, 0.7071f,
                    "fixed mode: dot radius in cells")
              .choice(&P::mode, "mode", DotMode::Tone, { "fixed", "tone" },
                      "fixed-size dots where there is specular light, or dot "
                      "area proportional to it")
              .real(&P::spec_threshold, "spec_threshold", 0.2f, 0.0f, 100.0f,
                    "specular intensity below which there are no dots (the "
                    "glossy sheen of every surface stays clean)")
              .real(&P::gain, "gain", 1.5f, 0.0f, 100.0f,
                    "tone mode: dot area = gain * (specular - "
                    "spec_threshold), clamped to 0..1")
              .color(&P::color, "color", glm::vec3(1.0f), "dot colour")
              .flag(&P::antialias, "antialias", true, "antialiased dot edges")
              .choice(&P::halftone, "halftone", Halftone::Off, { "off", "cmyk" },
                      "replace the frame by a four-colour print halftone, "
                      "separated in the parameter colour space (sRGB by "
                      "default) through OCIO")
              .vector4(&P::screen_angles, "screen_angles",
                       glm::vec4(15.0f, 75.0f, 0.0f, 45.0f), -360.0f, 360.0f,
                       "halftone screen angles in degrees for C, M, Y, K")
              .real(&P::black, "black", 1.0f, 0.0f, 1.0f,
                    "halftone grey-component replacement: how much of the "
                    "common C, M, Y becomes K");
    return table;
}

// Area of a dot of radius r (in cells) clipped to its unit cell.
float
dot_area(float r)
{
    const float pi = 3.14159265f;
    if (r <= 0.5f)
        return pi * r * r;
    r = std::min(r, 0.70710678f);
    float seg = r * r * std::acos(0.5f / r) - 0.5f * std::sqrt(r * r - 0.25f);
    return std::min(1.0f, pi * r * r - 4.0f * seg);
}

class DotsPass final : public Pass {
public:
    DotsPass(const DotsParams& p, const ShadeParams& shade)
        : m_p(p), m_shade(shade), m_light(shade)
    {
    }

    std::vector<Role> required_roles(const RoleQuery& has) const override
    {
        if (m_p.halftone == Halftone::Cmyk)
            return {};
        return m_light.required_roles(true, has);
    }
    std::vector<Role> optional_roles() const override
    {
        return { Role::Uv, Role::ObjectId, Role::Depth, Role::Alpha };
    }

    void prepare(const FrameSurvey& survey, const PrepareContext& context) override
    {
        if (m_p.halftone == Halftone::Off)
            m_light.prepare(survey, true);
        m_field.prepare(survey, m_p.space, m_p.density, m_p.pitch);
        m_color = context.param_color(m_p.color);
        m_cm = context.color;
        // Radius for a given area, by table: area(r) is monotonic.
        for (int i = 0; i < lut_size; ++i) {
            float target = float(i) / float(lut_size - 1), lo = 0, hi = 0.70710678f;
            for (int it = 0; it < 40; ++it) {
                float mid = 0.5f * (lo + hi);
                (dot_area(mid) < target ? lo : hi) = mid;
            }
            m_radius_for_area[size_t(i)] = i == 0 ? 0.0f : 0.5f * (lo + hi);
        }
    }

    int halo() const override
    {
        return m_p.halftone == Halftone::Cmyk ? PatternField::halo
                                              : std::max(PatternField::halo, max_centre_reach);
    }

    void run(const GBuffer& gb, PassTarget target, const OIIO::ROI& roi) const override
    {
        if (m_p.halftone == Halftone::Cmyk)
            run_halftone(gb, target, roi);
        else
            run_specular(gb, target, roi);
    }

private:
    static constexpr int lut_size = 257;
    /// How far (pixels, each axis) a dot's cell centre may be looked up: a
    /// dot larger than 64 px across, or a cell smeared across the frame at
    /// a grazing angle, is lit from its own pixel instead. Bounds the halo.
    static constexpr int max_centre_reach = 32;

    /// Tone mode: the fraction of a cell a dot covers.
    float tone_area(float spec) const
    {
        return std::clamp((spec - m_p.spec_threshold) * m_p.gain, 0.0f, 1.0f);
    }

    float radius_for_area(float a) const
    {
        float f = std::clamp(a, 0.0f, 1.0f) * float(lut_size - 1);
        int i = std::min(int(f), lut_size - 2);
        float t = f - float(i);
        return m_radius_for_area[size_t(i)] * (1 - t) + m_radius_for_area[size_t(i + 1)] * t;
    }

    /// Coverage of a dot of radius r at distance `dist` from its centre,
    /// for a pixel `fw` cells wide. Dots smaller than a pixel fade to their
    /// mean area instead of flickering.
    float dot_coverage(float dist, float r, float fw) const
    {
        if (r <= 0.0f)
            return 0.0f;
        if (!m_p.antialias)
            return dist < r ? 1.0f : 0.0f;
        // A dot cannot cover more of a pixel than its own area, so a
        // vanishing dot vanishes instead of leaving a half-grey pixel.
        const float area = dot_area(r);
        float edge = std::min(std::clamp(0.5f - (dist - r) / fw, 0.0f, 1.0f),
                              area / (fw * fw));
        return edge + (area - edge) * smoothstep(0.5f, 1.0f, fw);
    }

    /// Marks, per column of `roi`, whether a dot there could be lit: some
    /// pixel it could take its light from (its cell centre is at most
    /// max_centre_reach pixels away on each axis) has specular light above
    /// the threshold. Elsewhere every dot has radius 0 and coverage 0
    /// exactly. Most of a frame has no highlight, and this scan of one
    /// plane is far cheaper than the pattern lookups it saves. Returns
    /// whether any column is marked.
    bool columns_near_highlight(const GBuffer& gb, const OIIO::ROI& roi,
                                std::vector<char>& near) const
    {
        near.assign(size_t(roi.width()), 1);
        if (!m_light.uses_passes())
            return true;  // Phong: the scan would cost as much as the dots
        const OIIO::ROI& dw = gb.data_window();
        const int x0 = std::max(dw.xbegin, roi.xbegin - max_centre_reach),
                  x1 = std::min(dw.xend, roi.xend + max_centre_reach);
        thread_local std::vector<char> lit;
        lit.assign(size_t(x1 - x0), 0);
        bool any = false;
        for (int y = std::max(dw.ybegin, roi.ybegin - max_centre_reach);
             y < std::min(dw.yend, roi.yend + max_centre_reach); ++y)
            for (int x = x0; x < x1; ++x)
                if (!lit[size_t(x - x0)] && m_light.specular(gb, x, y) > m_p.spec_threshold)
                    lit[size_t(x - x0)] = any = 1;
        if (!any)
            return false;
        // A column is near a highlight when a lit column is within reach:
        // the distance to the nearest lit column on the left, then right.
        int since_lit = max_centre_reach + 1;
        thread_local std::vector<int> left;
        left.resize(size_t(x1 - x0));
        for (int x = x0; x < x1; ++x) {
            since_lit = lit[size_t(x - x0)] ? 0 : since_lit + 1;
            left[size_t(x - x0)] = since_lit;
        }
        since_lit = max_centre_reach + 1;
        for (int x = x1 - 1; x >= x0; --x) {
            since_lit = lit[size_t(x - x0)] ? 0 : since_lit + 1;
            if (x >= roi.xbegin && x < roi.xend)
                near[size_t(x - roi.xbegin)]
                    = std::min(since_lit, left[size_t(x - x0)]) <= max_centre_reach;
        }
        return true;
    }

    void run_specular(const GBuffer& gb, PassTarget target, const OIIO::ROI& roi) const
    {
        thread_local std::vector<char> near_highlight;
        if (!columns_near_highlight(gb, roi, near_highlight))
            return;  // the masks stay 0, the frame untouched
        const BackgroundTest bg(gb);
        const OIIO::ROI& dw = gb.data_window();
        const bool has_ids = gb.has(Role::ObjectId);
        for (int y = roi.ybegin; y < roi.yend; ++y)
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                if (!near_highlight[size_t(x - roi.xbegin)] || bg(x, y))
                    continue;
                const PatternSample ps = m_field.at(gb, x, y);
                const glm::vec2 local = ps.st - glm::floor(ps.st) - glm::vec2(0.5f);
                // The pixel under this dot's cell centre: st moves by
                // -local, so the screen moves by J^-1 (-local).
                int cx = x, cy = y;
                float det = glm::determinant(ps.jacobian);
                const glm::vec2 d = std::abs(det) > 1e-12f
                                        ? glm::inverse(ps.jacobian) * (-local)
                                        : glm::vec2(INFINITY);
                if (std::abs(d.x) <= float(max_centre_reach)
                    && std::abs(d.y) <= float(max_centre_reach)) {
                    int nx = std::clamp(x + int(std::lround(d.x)), dw.xbegin, dw.xend - 1);
                    int ny = std::clamp(y + int(std::lround(d.y)), dw.ybegin, dw.yend - 1);
                    bool same = !bg(nx, ny)
                                && (!has_ids
                                    || *gb.at(Role::ObjectId, nx, ny) == *gb.at(Role::ObjectId, x, y));
                    if (same) {
                        cx = nx;
                        cy = ny;
                    }
                }
                // Dots only where the surface is above the darkness
                // threshold, as in the paper.
                if (m_light.diffuse(gb, cx, cy) <= m_shade.threshold)
                    continue;
                const float spec = m_light.specular(gb, cx, cy);
                float r = 0.0f;
                if (m_p.mode == DotMode::Fixed)
                    r = spec > m_p.spec_threshold ? m_p.radius : 0.0f;
                else
                    r = radius_for_area(tone_area(spec));
                float c = dot_coverage(glm::length(local), r, footprint(ps));
                target.set_mask(x, y, c);
                if (c <= 0.0f)
                    continue;
                float* rgba = target.frame.rgba(x, y);
                for (int k = 0; k < 3; ++k)
                    rgba[k] = rgba[k] * (1.0f - c) + m_color[k] * rgba[3] * c;
            }
    }

    void run_halftone(const GBuffer& gb, PassTarget target, const OIIO::ROI& roi) const
    {
        // Separation in the parameter colour space through OCIO (sRGB
        // display values by default: what print separations are made
        // from); inks are ideal C, M, Y and K on white paper.
        const float deg = 3.14159265f / 180.0f;
        std::array<glm::mat2, 4> rot;
        for (int i = 0; i < 4; ++i) {
            float a = m_p.screen_angles[i] * deg;
            rot[size_t(i)] = glm::mat2(std::cos(a), std::sin(a), -std::sin(a), std::cos(a));
        }
        const std::array<glm::vec3, 4> ink = { glm::vec3(0, 1, 1), glm::vec3(1, 0, 1),
                                               glm::vec3(1, 1, 0), glm::vec3(0, 0, 0) };
        const int w = roi.width();
        std::vector<float> row(size_t(w) * 3);
        for (int y = roi.ybegin; y < roi.yend; ++y) {
            // One row of unpremultiplied colour into the separation space.
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                const float* rgba = target.frame.rgba(x, y);
                const float a = rgba[3];
                for (int k = 0; k < 3; ++k)
                    row[size_t(x - roi.xbegin) * 3 + size_t(k)]
                        = a > 0.0f ? rgba[k] / a : 0.0f;
            }
            if (m_cm)
                m_cm->working_to_param(row.data(), w);
            else
                for (float& v : row)
                    v = srgb_encode(v);
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                float* rgba = target.frame.rgba(x, y);
                float* sep = &row[size_t(x - roi.xbegin) * 3];
                const float a = rgba[3];
                if (a <= 0.0f) {
                    sep[0] = sep[1] = sep[2] = 0.0f;
                    continue;
                }
                glm::vec3 cmy = glm::vec3(1.0f)
                                - glm::clamp(glm::vec3(sep[0], sep[1], sep[2]), 0.0f, 1.0f);
                float K = std::min({ cmy.x, cmy.y, cmy.z }) * m_p.black;
                glm::vec4 amount(0.0f, 0.0f, 0.0f, K);
                for (int k = 0; k < 3; ++k)
                    amount[k] = K < 1.0f ? (cmy[k] - K) / (1.0f - K) : 0.0f;
                // Pattern sample for a surface-anchored screen.
                PatternSample ps = m_field.at(gb, x, y);
                glm::vec3 paper(1.0f);
                float coverage = 0.0f;
                for (int i = 0; i < 4; ++i) {
                    glm::vec2 st = rot[size_t(i)] * ps.st;
                    glm::mat2 J = rot[size_t(i)] * ps.jacobian;
                    glm::vec2 local = st - glm::floor(st) - glm::vec2(0.5f);
                    float c = dot_coverage(glm::length(local), radius_for_area(amount[i]),
                                           footprint({ st, J }));
                    paper *= glm::vec3(1.0f) - c * (glm::vec3(1.0f) - ink[size_t(i)]);
                    coverage = std::max(coverage, c);
                }
                target.set_mask(x, y, coverage);
                sep[0] = paper.x;
                sep[1] = paper.y;
                sep[2] = paper.z;
            }
            // Back to the working space, premultiplied again.
            if (m_cm)
                m_cm->param_to_working(row.data(), w);
            else
                for (int i = 0; i < w; ++i) {
                    glm::vec3 v = srgb_decode(glm::make_vec3(&row[size_t(i) * 3]));
                    row[size_t(i) * 3] = v.x;
                    row[size_t(i) * 3 + 1] = v.y;
                    row[size_t(i) * 3 + 2] = v.z;
                }
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                float* rgba = target.frame.rgba(x, y);
                if (rgba[3] <= 0.0f)
                    continue;
                for (int k = 0; k < 3; ++k)
                    rgba[k] = row[size_t(x - roi.xbegin) * 3 + size_t(k)] * rgba[3];
            }
        }
    }

    DotsParams m_p;
    ShadeParams m_shade;
    Lighting m_light;
    PatternField m_field;
    glm::vec3 m_color {};
    const ColorManagement* m_cm = nullptr;
    std::array<float, lut_size> m_radius_for_area {};
};

}  // namespace

PassInfo
dots_pass_info()
{
    return { "dots",
             "specular light as dots on a grid, or a CMYK print halftone "
             "(paper IV)",
             &dots_table().defs(), [](const ParamSet& set) {
                 return std::make_unique<DotsPass>(dots_table().resolve(set),
                                                   shade_table().resolve(set));
             } };
}

}  // namespace comicpass
