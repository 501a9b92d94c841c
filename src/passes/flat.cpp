// comicpass: the flat pass, the comic frame's base colour.
#include "passes.h"

#include <comicpass/error.h>

namespace comicpass {

namespace {

enum class FlatBase { Albedo, Beauty };

struct FlatParams {
    FlatBase base;
};

const ParamTable<FlatParams>&
flat_table()
{
    static const ParamTable<FlatParams> table
        = ParamTable<FlatParams>("flat").choice(
            &FlatParams::base, "base", FlatBase::Albedo, { "albedo", "beauty" },
            "base colour: the diffuse albedo (flat comic colour) or the "
            "renderer's beauty image");
    return table;
}

class FlatPass final : public Pass {
public:
    explicit FlatPass(const FlatParams& params) : m_params(params) {}

    std::vector<Role> required_roles(const RoleQuery&) const override
    {
        return { base_role() };
    }
    std::vector<Role> optional_roles() const override { return { Role::Alpha }; }

    void run(const GBuffer& gb, PassTarget target,
             const OIIO::ROI& roi) const override
    {
        // Renderers filter passes over the pixel, so the base colour is
        // already premultiplied by coverage, like the beauty.
        const Role base = base_role();
        const bool has_alpha = gb.has(Role::Alpha);
        for (int y = roi.ybegin; y < roi.yend; ++y) {
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                const glm::vec3 c = gb.vec3(base, x, y);
                float alpha = has_alpha ? *gb.at(Role::Alpha, x, y) : 1.0f;
                float* out = target.frame.rgba(x, y);
                out[0] = c[0];
                out[1] = c[1];
                out[2] = c[2];
                out[3] = alpha;
                target.set_mask(x, y, alpha);
            }
        }
    }

private:
    Role base_role() const
    {
        return m_params.base == FlatBase::Beauty ? Role::Beauty : Role::Albedo;
    }
    FlatParams m_params;
};

}  // namespace

PassInfo
flat_pass_info()
{
    return { "flat", "base colour from the albedo or beauty pass",
             &flat_table().defs(), [](const ParamSet& set) {
                 return std::make_unique<FlatPass>(flat_table().resolve(set));
             } };
}

}  // namespace comicpass
