// comicpass: the dots pass. Paper section IV: specular light shown as dots
// on a repeated UV grid, only where the surface is above the darkness
// threshold. On top of the paper: the specular light is read at each dot's
// cell centre, so a dot is whole or absent (the paper's proposed fix); dot
// area can follow the tone; antialiased edges; UV, screen or object space.
#include <algorithm>
#include <cmath>

#include "gbuffer/background.h"
#include "passes/common/dot_shape.h"
#include "passes/common/lighting.h"
#include "passes/common/pattern.h"

namespace comicpass {

namespace {

enum class DotMode { Fixed, Tone };

struct DotsParams {
    PatternSpace space;
    float density, pitch;
    float radius;
    DotMode mode;
    float spec_threshold, gain;
    glm::vec3 color;
    bool antialias;
    float reach;
};

const ParamTable<DotsParams>& dots_table()
{
    using P = DotsParams;
    static const ParamTable<P> table =
        ParamTable<P>("dots")
            .with(pattern_layout(&P::space, &P::density, &P::pitch,
                                 {PatternSpace::Object, 80.0f, 5.0f,
                                  "dot grid layout, as for shade.space",
                                  "grid repeats", "grid cell"}))
            .real(&P::radius, "radius", 0.35f, 0.0f, 0.7071f,
                  "fixed mode: dot radius in cells")
            .choice(&P::mode, "mode", DotMode::Tone, {"fixed", "tone"},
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
            .real(&P::reach, "reach", 32.0f, 1.0f, 1000.0f,
                  "how far (pixels, each axis) a dot takes its light from its "
                  "cell centre; a larger dot, or a cell smeared across the "
                  "frame at a grazing angle, is lit from its own pixel "
                  "(bounds the rows held around a strip)")
            .pixel_size(4.0f);
    return table;
}

/// A region's buffers, the scheduler's (Scratch::get).
struct DotsScratch {
    std::vector<char> near_highlight, lit;
    std::vector<int> lit_on_the_left;
};

/// What prepare() resolves for a frame.
struct DotsState final : PassState {
    explicit DotsState(const LightParams& light) : light(light) {}
    Lighting light;
    PatternField field;
    glm::vec3 color{};
};

class DotsPass final : public Pass {
public:
    DotsPass(const DotsParams& p, const LightParams& light)
        : m_p(p), m_light(light),
          max_centre_reach(std::max(1, int(std::ceil(p.reach))))
    {
    }

    PassDeclaration declare(const RoleQuery& has) const override
    {
        PassDeclaration d;
        d.roles = Lighting(m_light).roles(true, has);
        d.use_if_present({Role::ObjectId, Role::Depth, Role::Alpha});
        for (const RoleUse& use : PatternField::optional_roles(m_p.space))
            d.roles.push_back(use);
        d.halo_rows = std::max(PatternField::halo, max_centre_reach);
        d.blend = Blend::Ink;
        return d;
    }

    std::unique_ptr<PassState>
    prepare(const GBufferSurvey& survey,
            const PrepareContext& context) const override
    {
        auto state = std::make_unique<DotsState>(m_light);
        state->light.prepare(survey, true, *context.warnings);
        state->field.prepare(survey, m_p.space, m_p.density, m_p.pitch,
                             "dots.space", *context.warnings);
        state->color = context.param_color(m_p.color);
        return state;
    }

    void run(const RunContext& context, const PaintTarget& target,
             const Region& roi) const override
    {
        const DotsState& state = state_as<DotsState>(context.state);
        DotsScratch& scratch = context.scratch.get<DotsScratch>();
        if (!columns_near_highlight(state, context.gbuffer, roi, scratch))
            return; // the masks stay 0, the frame untouched
        target.paint_with([&](const auto& painter) {
            paint_dots(state, context.gbuffer, painter, roi,
                       scratch.near_highlight);
        });
    }

private:
    /// Tone mode: the fraction of a cell a dot covers.
    float tone_area(float spec) const
    {
        return std::clamp((spec - m_p.spec_threshold) * m_p.gain, 0.0f, 1.0f);
    }

    /// Marks, per column of `roi`, whether a dot there could be lit: some
    /// pixel it could take its light from (its cell centre is at most
    /// max_centre_reach pixels away on each axis) has specular light above
    /// the threshold. Elsewhere every dot has radius 0 and coverage 0
    /// exactly. Most of a frame has no highlight, and this scan of one
    /// plane is far cheaper than the pattern lookups it saves. Returns
    /// whether any column is marked.
    bool columns_near_highlight(const DotsState& state, const GBuffer& gb,
                                const Region& roi, DotsScratch& scratch) const
    {
        std::vector<char>& near = scratch.near_highlight;
        near.assign(size_t(roi.width()), 1);
        if (!state.light.uses_passes())
            return true; // Phong: the scan would cost as much as the dots
        const Region& dw = gb.data_window();
        const int x0 = std::max(dw.xbegin, roi.xbegin - max_centre_reach),
                  x1 = std::min(dw.xend, roi.xend + max_centre_reach);
        std::vector<char>& lit = scratch.lit;
        lit.assign(size_t(x1 - x0), 0);
        for (int y = std::max(dw.ybegin, roi.ybegin - max_centre_reach);
             y < std::min(dw.yend, roi.yend + max_centre_reach); ++y)
            state.light.mark_specular_above(gb, y, x0, x1, m_p.spec_threshold,
                                            lit.data());
        const bool any = std::find(lit.begin(), lit.end(), 1) != lit.end();
        if (!any)
            return false;
        // A column is near a highlight when a lit column is within reach:
        // the distance to the nearest lit column on the left, then right.
        int since_lit = max_centre_reach + 1;
        std::vector<int>& left = scratch.lit_on_the_left;
        left.resize(size_t(x1 - x0));
        for (int x = x0; x < x1; ++x) {
            since_lit = lit[size_t(x - x0)] ? 0 : since_lit + 1;
            left[size_t(x - x0)] = since_lit;
        }
        since_lit = max_centre_reach + 1;
        for (int x = x1 - 1; x >= x0; --x) {
            since_lit = lit[size_t(x - x0)] ? 0 : since_lit + 1;
            if (x >= roi.xbegin && x < roi.xend)
                near[size_t(x - roi.xbegin)] =
                    std::min(since_lit, left[size_t(x - x0)]) <=
                    max_centre_reach;
        }
        return true;
    }

    /// Coverage at (x, y) of the dot of its cell in the layout `ps`.
    float dot_coverage(const DotsState& state, const GBuffer& gb,
                       const BackgroundTest& bg, const PatternSample& ps, int x,
                       int y, bool has_ids) const
    {
        const Region& dw = gb.data_window();
        const glm::vec2 local = ps.st - glm::floor(ps.st) - glm::vec2(0.5f);
        // The pixel under this dot's cell centre: st moves by -local, so
        // the screen moves by J^-1 (-local).
        int cx = x, cy = y;
        float det = glm::determinant(ps.jacobian);
        const glm::vec2 d = std::abs(det) > 1e-12f
                                ? glm::inverse(ps.jacobian) * (-local)
                                : glm::vec2(INFINITY);
        if (std::abs(d.x) <= float(max_centre_reach) &&
            std::abs(d.y) <= float(max_centre_reach)) {
            int nx =
                std::clamp(x + int(std::lround(d.x)), dw.xbegin, dw.xend - 1);
            int ny =
                std::clamp(y + int(std::lround(d.y)), dw.ybegin, dw.yend - 1);
            bool same =
                !bg(nx, ny) && (!has_ids || *gb.at(Role::ObjectId, nx, ny) ==
                                                *gb.at(Role::ObjectId, x, y));
            if (same) {
                cx = nx;
                cy = ny;
            }
        }
        // Dots only where the surface is above the darkness threshold, as
        // in the paper.
        if (state.light.diffuse(gb, cx, cy) <= m_light.threshold)
            return 0.0f;
        const float spec = state.light.specular(gb, cx, cy);
        float r = 0.0f;
        if (m_p.mode == DotMode::Fixed)
            r = spec > m_p.spec_threshold ? m_p.radius : 0.0f;
        else
            r = DotShape::instance().radius_for_area(tone_area(spec));
        return DotShape::coverage(glm::length(local), r, footprint(ps),
                                  m_p.antialias);
    }

    template <class Painter>
    void paint_dots(const DotsState& state, const GBuffer& gb,
                    const Painter& painter, const Region& roi,
                    const std::vector<char>& near_highlight) const
    {
        const BackgroundTest bg(gb);
        const bool has_ids = gb.has(Role::ObjectId);
        for (int y = roi.ybegin; y < roi.yend; ++y)
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                if (!near_highlight[size_t(x - roi.xbegin)] || bg(x, y))
                    continue;
                const PatternBlend blend = state.field.at(gb, x, y);
                float c = 0.0f;
                for (int i = 0; i < blend.count; ++i)
                    c += blend.weights[size_t(i)] *
                         dot_coverage(state, gb, bg, blend.layouts[size_t(i)],
                                      x, y, has_ids);
                if (c <= 0.0f) {
                    painter.set_mask(x, y, c);
                    continue;
                }
                painter.paint(x, y, state.color, c);
            }
    }

    DotsParams m_p;
    LightParams m_light;
    /// How far (whole pixels, each axis) a dot's cell centre may be looked
    /// up (dots.reach). Bounds the halo.
    const int max_centre_reach;
};

} // namespace

PassInfo dots_pass_info()
{
    return {"dots", "specular light as dots on a grid (paper IV)",
            &dots_table().defs(), [](const ParamSet& set) {
                return std::make_unique<DotsPass>(dots_table().resolve(set),
                                                  light_table().resolve(set));
            }};
}

} // namespace comicpass
