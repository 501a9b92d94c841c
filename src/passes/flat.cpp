// comicpass: the flat pass, the comic frame's base colour.
#include "passes/pass.h"

namespace comicpass {

namespace {

enum class FlatBase { Albedo, Beauty };

struct FlatParams {
    FlatBase base;
};

const ParamTable<FlatParams>& flat_table()
{
    static const ParamTable<FlatParams> table =
        ParamTable<FlatParams>("flat").choice(
            &FlatParams::base, "base", FlatBase::Albedo, {"albedo", "beauty"},
            "base colour: the diffuse albedo (flat comic colour) or the "
            "renderer's beauty image");
    return table;
}

class FlatPass final : public Pass {
public:
    explicit FlatPass(const FlatParams& params) : m_params(params) {}

    PassDeclaration declare(const RoleQuery&) const override
    {
        // The albedo is flat comic colour: half precision is plenty.
        const Storage base =
            base_role() == Role::Albedo ? Storage::Half : Storage::Float;
        return {{{base_role(), base},
                 {Role::Alpha, Storage::Float, false},
                 {Role::Depth, Storage::Float, false}},
                0,
                Blend::Base};
    }

    std::unique_ptr<PassState> prepare(const GBufferSurvey&,
                                       const PrepareContext&) const override
    {
        return std::make_unique<PassState>();
    }

    void run(const RunContext& context, const PaintTarget& target,
             const Region& roi) const override
    {
        // Renderers filter passes over the pixel, so the base colour is
        // already premultiplied by coverage, like the beauty. An opaque
        // film (alpha 1 everywhere) covers the pixels where its depth says
        // there is no surface with the world, whose albedo is black: none
        // of it is the comic's, so the paper shows there. (A resampled
        // G-buffer's depth spreads the background's far value over edges
        // whose alpha rings to 1: their albedo is not black, and they
        // stay.)
        const GBuffer& gb = context.gbuffer;
        const Role base = base_role();
        const bool has_alpha = gb.has(Role::Alpha),
                   has_depth = gb.has(Role::Depth);
        target.paint_with([&](const auto& painter) {
            for (int y = roi.ybegin; y < roi.yend; ++y)
                for (int x = roi.xbegin; x < roi.xend; ++x) {
                    const float coverage =
                        has_alpha ? *gb.at(Role::Alpha, x, y) : 1.0f;
                    const glm::vec3 colour = gb.vec3(base, x, y);
                    if (coverage >= 1.0f && has_depth &&
                        is_background_depth(*gb.at(Role::Depth, x, y)) &&
                        (base != Role::Albedo || colour == glm::vec3(0.0f)))
                        painter.paint(x, y, glm::vec3(0.0f), 0.0f);
                    else
                        painter.paint(x, y, colour, coverage);
                }
        });
    }

private:
    Role base_role() const
    {
        return m_params.base == FlatBase::Beauty ? Role::Beauty : Role::Albedo;
    }
    FlatParams m_params;
};

} // namespace

PassInfo flat_pass_info()
{
    return {"flat", "base colour from the albedo or beauty pass",
            &flat_table().defs(), [](const ParamSet& set) {
                return std::make_unique<FlatPass>(flat_table().resolve(set));
            }};
}

} // namespace comicpass
