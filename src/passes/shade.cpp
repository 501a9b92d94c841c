// comicpass: the shade pass. Paper section III: two-tone shading, where
// light at or below a threshold switches to diagonal line hatching whose
// width is smoothstep(1, 0.1, I / threshold)^(1 / growth). On top of the
// paper: analytically antialiased lines, hatching laid out in UV, screen or
// object space, a crosshatch layer, darkened-albedo ink, pen strokes from a
// tonal art map (shade.style=strokes), and N-band cel shading.
#include <array>
#include <cmath>
#include <memory>
#include <string>

#include "passes/common/lighting.h"
#include "passes/common/pass_util.h"
#include "passes/common/pattern.h"
#include "passes/common/tonal_art_map.h"
#include "util/simd4.h"

namespace comicpass {

namespace {

enum class InkColorMode { Static, Darken };
enum class HatchStyle { Lines, Strokes };

struct ShadeParams {
    HatchStyle style;
    std::string strokes;
    float growth, max_ink;
    PatternSpace space;
    float density, pitch;
    bool flip, antialias;
    glm::vec3 ink_color;
    InkColorMode ink_mode;
    float darken;
    bool crosshatch;
    float crosshatch_start;
    int bands;
    float band_softness, band_min;
};

const ParamTable<ShadeParams>& shade_table()
{
    using P = ShadeParams;
    static const ParamTable<P> table =
        ParamTable<P>("shade")
            .choice(&P::style, "style", HatchStyle::Lines, {"lines", "strokes"},
                    "hatching as antialiased straight lines, or as pen "
                    "strokes from a tonal art map (tapered, bent, "
                    "crosshatched in the dark; shade.strokes)")
            .path(&P::strokes, "strokes",
                  "style=strokes: a PNG tonal art map of your own, its "
                  "tones side by side from the lightest (see the guide); "
                  "empty is the bundled one")
            .real(&P::growth, "growth", 1.0f, 0.01f, 100.0f,
                  "how fast lines thicken in the dark (paper's growth "
                  "factor)")
            .real(&P::max_ink, "max_ink", 0.8f, 0.0f, 1.0f,
                  "line width in full shadow, as a fraction of the period "
                  "(1 is the paper's solid black)")
            .with(pattern_layout(
                &P::space, &P::density, &P::pitch,
                {PatternSpace::Object, 40.0f, 6.0f,
                 "hatch layout: UV repeats (paper), constant pitch on "
                 "screen, or on the surface (UVs, else the position pass) "
                 "in self-similar octaves that keep the pitch at any "
                 "distance",
                 "line repeats", "line period"}))
            .flag(&P::flip, "flip", false,
                  "hatch along the other diagonal (x + y instead of x - y)")
            .flag(&P::antialias, "antialias", true,
                  "box-filtered line coverage from the pattern's screen "
                  "derivatives")
            .color(&P::ink_color, "ink_color", glm::vec3(0.0f),
                   "hatching ink (static ink mode)")
            .choice(&P::ink_mode, "ink_mode", InkColorMode::Static,
                    {"static", "darken"},
                    "fixed ink colour, or a darker variant of the albedo")
            .real(&P::darken, "darken", 0.3f, 0.0f, 1.0f,
                  "albedo multiplier of the darken ink mode")
            .flag(&P::crosshatch, "crosshatch", true,
                  "add a perpendicular layer in the deepest shadow")
            .real(&P::crosshatch_start, "crosshatch_start", 0.5f, 0.0f, 1.0f,
                  "the crosshatch starts below this fraction of the "
                  "threshold")
            .integer(&P::bands, "bands", 0, 0, 16,
                     "cel shading in N flat tones instead of hatching (0 "
                     "or 1 is off)")
            .real(&P::band_softness, "band_softness", 0.1f, 0.0f, 1.0f,
                  "width of the antialiased step between bands, as a "
                  "fraction of a band")
            .real(&P::band_min, "band_min", 0.35f, 0.0f, 1.0f,
                  "brightness of the darkest band");
    return table;
}

/// Box-filtered coverage of lines of duty `width` centred on the integers
/// of `s`, over a pixel `footprint` wide (in periods).
float line_coverage(float s, float width, float footprint, bool antialias)
{
    if (width <= 0.0f)
        return 0.0f;
    if (width >= 1.0f)
        return 1.0f;
    const float h = 0.5f * width;
    if (!antialias) {
        float f = s - std::floor(s);
        return (f < h || f >= 1.0f - h) ? 1.0f : 0.0f;
    }
    // Integral of the line indicator from 0 to s.
    auto integral = [&](float t) {
        float fl = std::floor(t), f = t - fl;
        return fl * width + std::min(f, h) + std::max(0.0f, f - (1.0f - h));
    };
    const float fw = std::max(footprint, 1e-4f);
    return std::clamp((integral(s + 0.5f * fw) - integral(s - 0.5f * fw)) / fw,
                      0.0f, 1.0f);
}

/// line_coverage() with antialiasing of four lines at once, operation for
/// operation (the same bits).
vfloat4 line_coverage4(const vfloat4& s, const vfloat4& width,
                       const vfloat4& footprint)
{
    using OIIO::simd::select;
    const vfloat4 h = vfloat4(0.5f) * width, zero = vfloat4::Zero();
    const auto integral = [&](const vfloat4& t) {
        const vfloat4 fl = floor4(t), f = t - fl;
        return fl * width + OIIO::simd::min(h, f) +
               max4(zero, f - (vfloat4::One() - h));
    };
    const vfloat4 fw = max4(footprint, vfloat4(1e-4f)),
                  half_fw = vfloat4(0.5f) * fw;
    const vfloat4 c =
        clamp4((integral(s + half_fw) - integral(s - half_fw)) / fw, zero,
               vfloat4::One());
    return select(width <= zero, zero,
                  select(width >= vfloat4::One(), vfloat4::One(), c));
}

/// The tonal art map of style=strokes: the bundled one, or the user's,
/// read once when the pass is made.
std::shared_ptr<const TonalArtMap> stroke_map(const ShadeParams& p)
{
    if (p.style != HatchStyle::Strokes)
        return nullptr;
    if (p.strokes.empty())
        return std::shared_ptr<const TonalArtMap>(&TonalArtMap::bundled(),
                                                  [](const TonalArtMap*) {});
    return std::make_shared<const TonalArtMap>(TonalArtMap::load(p.strokes));
}

/// What prepare() resolves for a frame.
struct ShadeState final : PassState {
    explicit ShadeState(const LightParams& p) : light(p) {}
    Lighting light;
    PatternField field;
    glm::vec3 ink{};
};

class ShadePass final : public Pass {
public:
    ShadePass(const ShadeParams& p, const LightParams& light)
        : m_p(p), m_light(light), m_strokes(stroke_map(p))
    {
    }

    PassDeclaration declare(const RoleQuery& has) const override
    {
        PassDeclaration d;
        d.roles = Lighting(m_light).roles(false, has);
        d.use_if_present({Role::Depth, Role::Alpha, Role::ObjectId});
        if (m_p.bands < 2)
            for (const RoleUse& use : PatternField::optional_roles(m_p.space))
                d.roles.push_back(use);
        if (m_p.ink_mode == InkColorMode::Darken)
            d.use_if_present({Role::Albedo}, Storage::Half);
        d.halo_rows = PatternField::halo;
        // Bands scale the colour; hatching inks inside the base's coverage,
        // with a fixed ink or the (premultiplied) darkened albedo.
        d.blend = m_p.bands >= 2 ? Blend::Multiply
                  : darkens(has) ? Blend::InkPremultiplied
                                 : Blend::Ink;
        return d;
    }

    std::unique_ptr<PassState>
    prepare(const GBufferSurvey& survey,
            const PrepareContext& context) const override
    {
        auto state = std::make_unique<ShadeState>(m_light);
        state->light.prepare(survey, false, *context.warnings);
        state->field.prepare(survey, m_p.space, m_p.density, m_p.pitch,
                             "shade.space", *context.warnings);
        state->ink = context.param_color(m_p.ink_color);
        if (m_p.ink_mode == InkColorMode::Darken && !darkens(has_role(survey)))
            context.warnings->warn(
                survey.header().source,
                "shade.ink_mode=darken needs the albedo pass, which the "
                "file lacks; hatching with shade.ink_color instead");
        return state;
    }

    void run(const RunContext& context, const PaintTarget& target,
             const Region& roi) const override
    {
        const GBuffer& gb = context.gbuffer;
        const ShadeState& state = state_as<ShadeState>(context.state);
        const BackgroundTest bg(gb);
        const bool darken = darkens([&](Role r) { return gb.has(r); });
        // Lines in object space, the usual hatching, go four pixels at a
        // time from the field to the ink.
        const bool four_lines = m_p.bands < 2 && !m_strokes && m_p.antialias &&
                                state.field.four_at_a_time(gb);
        target.paint_with([&](const auto& painter) {
            // Four pixels at a time, so the pattern's field is too.
            std::array<PatternBlend, 4> blends;
            alignas(16) std::array<float, 4> ink{};
            for (int y = roi.ybegin; y < roi.yend; ++y)
                for (int x0 = roi.xbegin; x0 < roi.xend; x0 += 4) {
                    const int n = std::min(4, roi.xend - x0);
                    std::array<float, 4> light{};
                    std::array<bool, 4> surface{};
                    bool hatched = false;
                    for (int l = 0; l < n; ++l) {
                        surface[size_t(l)] = !bg(x0 + l, y);
                        if (!surface[size_t(l)])
                            continue;
                        light[size_t(l)] = state.light.diffuse(gb, x0 + l, y);
                        hatched |= m_p.bands < 2 &&
                                   !(light[size_t(l)] > m_light.threshold);
                    }
                    if (hatched && four_lines && n == 4) {
                        hatch_four(state.field.octaves_four(gb, x0, y), light)
                            .store(ink.data());
                        for (int l = 0; l < n; ++l)
                            if (surface[size_t(l)])
                                paint_hatch(painter, gb, state, x0 + l, y,
                                            ink[size_t(l)], darken);
                        continue;
                    }
                    if (hatched)
                        state.field.at_run(gb, x0, y, n, blends);
                    for (int l = 0; l < n; ++l)
                        if (surface[size_t(l)])
                            shade_pixel(painter, gb, state, x0 + l, y,
                                        light[size_t(l)], blends[size_t(l)],
                                        darken);
                }
        });
    }

private:
    bool darkens(const RoleQuery& has) const
    {
        return m_p.ink_mode == InkColorMode::Darken && has(Role::Albedo);
    }

    /// A surface pixel lit `I`, its pattern `blend` (where it is hatched).
    template <class Painter>
    void shade_pixel(const Painter& painter, const GBuffer& gb,
                     const ShadeState& state, int x, int y, float I,
                     const PatternBlend& blend, bool darken) const
    {
        if (m_p.bands >= 2) {
            const float b = band(I);
            painter.paint(x, y, glm::vec3(b), 1.0f - b);
            return;
        }
        paint_hatch(painter, gb, state, x, y, hatch(blend, I), darken);
    }

    /// Hatching ink `c` at a surface pixel.
    template <class Painter>
    void paint_hatch(const Painter& painter, const GBuffer& gb,
                     const ShadeState& state, int x, int y, float c,
                     bool darken) const
    {
        if (c <= 0.0f) {
            painter.set_mask(x, y, c);
            return;
        }
        // Ink is premultiplied by the pixel's coverage, like the base.
        painter.paint(
            x, y, darken ? gb.vec3(Role::Albedo, x, y) * m_p.darken : state.ink,
            c);
    }

    /// hatch() of four pixels lit `light`, their pattern `o` (lines, with
    /// antialiasing): each octave's lines four pixels at a time, the same
    /// operations, so the same bits.
    vfloat4 hatch_four(const PatternOctaves4& o,
                       const std::array<float, 4>& light) const
    {
        alignas(16) std::array<float, 4> width{}, cross_width{};
        for (size_t l = 0; l < 4; ++l) {
            if (light[l] > m_light.threshold)
                continue; // no ink
            width[l] = line_width(light[l], m_light.threshold);
            if (m_p.crosshatch)
                cross_width[l] = line_width(light[l], m_light.threshold *
                                                          m_p.crosshatch_start);
        }
        const vfloat4 one = vfloat4::One();
        vfloat4 ink = vfloat4::Zero();
        // A layout a pixel does not use has weight 0 there: it adds 0.
        for (int a = 0; a < o.count; ++a) {
            const PatternOctaves4::Layout& layout = o.layouts[size_t(a)];
            for (int octave = 0; octave < 2; ++octave) {
                const vfloat4 scale =
                    octave == 0 ? o.coarse : vfloat4(2.0f) * o.coarse;
                const vfloat4 weight = octave == 0
                                           ? layout.weight * (one - o.fine)
                                           : layout.weight * o.fine;
                const vfloat4 sx = layout.s * scale, sy = layout.t * scale,
                              j00 = layout.ds_dx * scale,
                              j01 = layout.dt_dx * scale,
                              j10 = layout.ds_dy * scale,
                              j11 = layout.dt_dy * scale;
                // hatch_blend()'s lines along a diagonal, and its
                // crosshatch.
                const auto line = [&](bool other_diagonal, const vfloat4& w) {
                    const vfloat4 sign(other_diagonal ? 1.0f : -1.0f);
                    return line_coverage4(
                        sx + sign * sy, w,
                        OIIO::simd::abs(j00 + sign * j01) +
                            OIIO::simd::abs(j10 + sign * j11));
                };
                vfloat4 c = line(m_p.flip, vfloat4(width.data()));
                if (m_p.crosshatch)
                    c = one -
                        (one - c) * (one - line(!m_p.flip,
                                                vfloat4(cross_width.data())));
                ink = ink + weight * c;
            }
        }
        return ink;
    }

    /// Ink coverage of the hatching at a pixel of intensity `I` whose
    /// pattern is `blend`: its layouts blended.
    float hatch(const PatternBlend& blend, float I) const
    {
        if (I > m_light.threshold)
            return 0.0f;
        if (m_strokes)
            return strokes(blend, I);
        // The lines' widths depend on the light alone: once a pixel, not
        // once a layout.
        const float width = line_width(I, m_light.threshold);
        const float cross_width =
            m_p.crosshatch
                ? line_width(I, m_light.threshold * m_p.crosshatch_start)
                : 0.0f;
        return hatch_blend(blend, width, cross_width);
    }

    /// Ink coverage of the hatching laid out as `blend`, its lines `width`
    /// and the crosshatch's `cross_width` wide: every layer of every layout
    /// four lines at a time.
    float hatch_blend(const PatternBlend& blend, float width,
                      float cross_width) const
    {
        constexpr int most = 2 * PatternBlend::max_layouts;
        const int layers = m_p.crosshatch ? 2 : 1, lines = blend.count * layers;
        alignas(16) std::array<float, most> s, fw, w, c;
        // The last four's unused lanes: no line.
        for (int k = lines; k % 4 != 0; ++k)
            s[size_t(k)] = fw[size_t(k)] = w[size_t(k)] = 0.0f;
        for (int i = 0; i < blend.count; ++i)
            for (int l = 0; l < layers; ++l) {
                // s = x - y (or x + y): lines along a diagonal of the
                // pattern, the crosshatch along the other.
                const bool other_diagonal = (l == 1) != m_p.flip;
                const float sign = other_diagonal ? 1.0f : -1.0f;
                const PatternSample& ps = blend.layouts[size_t(i)];
                const size_t k = size_t(i * layers + l);
                s[k] = ps.st.x + sign * ps.st.y;
                fw[k] = std::abs(ps.jacobian[0][0] + sign * ps.jacobian[0][1]) +
                        std::abs(ps.jacobian[1][0] + sign * ps.jacobian[1][1]);
                w[k] = l == 0 ? width : cross_width;
            }
        if (m_p.antialias)
            for (int k = 0; k < lines; k += 4)
                line_coverage4(vfloat4(&s[size_t(k)]), vfloat4(&w[size_t(k)]),
                               vfloat4(&fw[size_t(k)]))
                    .store(&c[size_t(k)]);
        else
            for (size_t k = 0; k < size_t(lines); ++k)
                c[k] = line_coverage(s[k], w[k], fw[k], false);
        float ink = 0.0f;
        for (int i = 0; i < blend.count; ++i) {
            float layout = c[size_t(i * layers)];
            if (layers == 2)
                layout =
                    1.0f - (1.0f - layout) * (1.0f - c[size_t(i * layers + 1)]);
            ink += blend.weights[size_t(i)] * layout;
        }
        return ink;
    }

    /// Ink of the tonal art map at one pixel: the paper's darkness picks
    /// the tone, each layout's footprint the resolution.
    float strokes(const PatternBlend& blend, float I) const
    {
        const TonalArtMap& map = *m_strokes;
        const float tone =
            float(map.tones()) * line_width(I, m_light.threshold) / m_p.max_ink;
        const float periods_per_tile =
            float(map.size()) / TonalArtMap::texels_per_period;
        float c = 0.0f;
        for (int i = 0; i < blend.count; ++i) {
            const PatternSample& ps = blend.layouts[size_t(i)];
            const glm::vec2 st(m_p.flip ? -ps.st.x : ps.st.x, ps.st.y);
            c += blend.weights[size_t(i)] *
                 map.ink(tone, st / periods_per_tile,
                         footprint(ps) * TonalArtMap::texels_per_period);
        }
        return c;
    }

    /// The paper's line width for intensity `I` under `threshold` (0 above
    /// it).
    float line_width(float I, float threshold) const
    {
        if (threshold <= 0.0f || I > threshold)
            return 0.0f;
        const float t = smoothstep(1.0f, 0.1f, I / threshold);
        return m_p.max_ink *
               (m_p.growth == 1.0f ? t : std::pow(t, 1.0f / m_p.growth));
    }

    /// Brightness of the cel band for intensity `I`.
    float band(float I) const
    {
        const int n = m_p.bands;
        float q = std::clamp(I, 0.0f, 1.0f) * float(n);
        float k = std::min(std::floor(q), float(n - 1));
        float t = k;
        if (k < float(n - 1)) {
            float soft = std::clamp(m_p.band_softness, 1e-4f, 1.0f);
            t += smoothstep(1.0f - soft, 1.0f, q - k);
        }
        return m_p.band_min + (1.0f - m_p.band_min) * t / float(n - 1);
    }

    ShadeParams m_p;
    LightParams m_light;
    std::shared_ptr<const TonalArtMap> m_strokes; ///< style=strokes
};

} // namespace

PassInfo shade_pass_info()
{
    return {"shade",
            "two-tone shading with line hatching or pen strokes, or cel bands "
            "(paper III)",
            &shade_table().defs(), [](const ParamSet& set) {
                return std::make_unique<ShadePass>(shade_table().resolve(set),
                                                   light_table().resolve(set));
            }};
}

} // namespace comicpass
