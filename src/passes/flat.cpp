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
        return {{{base_role(), base}, {Role::Alpha, Storage::Float, false}},
                0,
                Blend::Base};
    }

    std::unique_ptr<PassState> prepare(const FrameSurvey&,
                                       const PrepareContext&) const override
    {
        return std::make_unique<PassState>();
    }

    void run(const RunContext& context, const PaintTarget& target,
             const Region& roi) const override
    {
        // Renderers filter passes over the pixel, so the base colour is
        // already premultiplied by coverage, like the beauty.
        const GBuffer& gb = context.gbuffer;
        const Role base = base_role();
        const bool has_alpha = gb.has(Role::Alpha);
        target.paint_with([&](const auto& painter) {
            for (int y = roi.ybegin; y < roi.yend; ++y)
                for (int x = roi.xbegin; x < roi.xend; ++x)
                    painter.paint(x, y, gb.vec3(base, x, y),
                                  has_alpha ? *gb.at(Role::Alpha, x, y) : 1.0f);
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
