// comicpass: the halftone pass: the frame composited so far, reprinted as
// a four-colour (CMYK) Ben-Day halftone on white paper, as comics were
// printed. Its screens can be fixed on the page or laid on the surfaces.
#include <array>
#include <cmath>

#include <glm/gtc/constants.hpp>

#include <comicpass/color.h>

#include "passes/common/dot_shape.h"
#include "passes/common/pattern.h"

namespace comicpass {

namespace {

struct HalftoneParams {
    PatternSpace space;
    float density, pitch;
    bool antialias;
    glm::vec4 screen_angles;
    float black;
};

const ParamTable<HalftoneParams>& halftone_table()
{
    using P = HalftoneParams;
    static const ParamTable<P> table =
        ParamTable<P>("halftone")
            .with(pattern_layout(&P::space, &P::density, &P::pitch,
                                 {PatternSpace::Screen, 80.0f, 4.0f,
                                  "screen layout: fixed on the page (as "
                                  "printed), or on the surfaces as for "
                                  "shade.space",
                                  "screen cells", "screen cell"}))
            .flag(&P::antialias, "antialias", true, "antialiased dot edges")
            .vector4(&P::screen_angles, "screen_angles",
                     glm::vec4(15.0f, 75.0f, 0.0f, 45.0f), -360.0f, 360.0f,
                     "screen angles in degrees for C, M, Y, K")
            .real(&P::black, "black", 1.0f, 0.0f, 1.0f,
                  "grey-component replacement: how much of the common C, M, Y "
                  "becomes K");
    return table;
}

/// A region's buffers, the scheduler's (Scratch::get): a row of colour in
/// the separation space, and of dot coverage.
struct HalftoneScratch {
    std::vector<float> row, coverage;
};

struct HalftoneState final : PassState {
    PatternField field;
    const ColorManagement* color = nullptr;
    std::array<glm::mat2, 4> rotation;
};

class HalftonePass final : public Pass {
public:
    explicit HalftonePass(const HalftoneParams& p) : m_p(p) {}

    PassDeclaration declare(const RoleQuery&) const override
    {
        PassDeclaration d;
        d.use_if_present({Role::ObjectId, Role::Depth, Role::Alpha});
        for (const RoleUse& use : PatternField::optional_roles(m_p.space))
            d.roles.push_back(use);
        d.halo_rows = PatternField::halo;
        d.blend = Blend::Recolour;
        d.reads_frame = true;
        return d;
    }

    std::unique_ptr<PassState>
    prepare(const GBufferSurvey& survey,
            const PrepareContext& context) const override
    {
        auto state = std::make_unique<HalftoneState>();
        state->field.prepare(survey, m_p.space, m_p.density, m_p.pitch,
                             "halftone.space", *context.warnings);
        state->color = context.color;
        const float deg = glm::pi<float>() / 180.0f;
        for (int i = 0; i < 4; ++i) {
            const float a = m_p.screen_angles[i] * deg;
            state->rotation[size_t(i)] =
                glm::mat2(std::cos(a), std::sin(a), -std::sin(a), std::cos(a));
        }
        return state;
    }

    void run(const RunContext& context, const PaintTarget& target,
             const Region& roi) const override
    {
        // Separation in the parameter colour space through OCIO (sRGB
        // display values by default: what print separations are made
        // from); inks are ideal C, M, Y and K on white paper.
        const HalftoneState& state = state_as<HalftoneState>(context.state);
        const int w = roi.width();
        HalftoneScratch& scratch = context.scratch.get<HalftoneScratch>();
        std::vector<float>& row = scratch.row;
        std::vector<float>& coverage = scratch.coverage;
        row.resize(size_t(w) * 3);
        coverage.resize(size_t(w));
        for (int y = roi.ybegin; y < roi.yend; ++y) {
            // The row composited so far (frame rows are contiguous RGBA);
            // painting recolours it but keeps its alpha.
            const float* below = target.below(roi.xbegin, y);
            // One row of unpremultiplied colour into the separation space.
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                const float* rgba = below + 4 * size_t(x - roi.xbegin);
                const float a = rgba[3];
                for (int k = 0; k < 3; ++k)
                    row[size_t(x - roi.xbegin) * 3 + size_t(k)] =
                        a > 0.0f ? rgba[k] / a : 0.0f;
            }
            state.color->working_to_param(row.data(), w);
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                float* sep = &row[size_t(x - roi.xbegin) * 3];
                if (below[4 * size_t(x - roi.xbegin) + 3] <= 0.0f) {
                    sep[0] = sep[1] = sep[2] = 0.0f;
                    continue;
                }
                // The print of each layout of the screen, blended.
                const PatternBlend blend =
                    state.field.at(context.gbuffer, x, y);
                glm::vec3 paper(0.0f);
                float& mask = coverage[size_t(x - roi.xbegin)];
                mask = 0.0f;
                for (int i = 0; i < blend.count; ++i) {
                    float c = 0.0f;
                    paper += blend.weights[size_t(i)] *
                             print(state, blend.layouts[size_t(i)],
                                   glm::vec3(sep[0], sep[1], sep[2]), c);
                    mask += blend.weights[size_t(i)] * c;
                }
                sep[0] = paper.x;
                sep[1] = paper.y;
                sep[2] = paper.z;
            }
            // Back to the working space, premultiplied again.
            state.color->param_to_working(row.data(), w);
            target.paint_with([&](const auto& painter) {
                for (int x = roi.xbegin; x < roi.xend; ++x) {
                    const float a = below[4 * size_t(x - roi.xbegin) + 3];
                    if (a <= 0.0f)
                        continue;
                    const float* c = &row[size_t(x - roi.xbegin) * 3];
                    painter.paint(x, y, glm::vec3(c[0] * a, c[1] * a, c[2] * a),
                                  coverage[size_t(x - roi.xbegin)]);
                }
            });
        }
    }

private:
    /// The printed colour of one pixel of separation-space colour `sep`:
    /// C, M, Y and K screens over white paper. `coverage` is the largest
    /// dot coverage of the four, the pass's mask.
    glm::vec3 print(const HalftoneState& state, const PatternSample& ps,
                    const glm::vec3& sep, float& coverage) const
    {
        static const std::array<glm::vec3, 4> ink = {
            glm::vec3(0, 1, 1), glm::vec3(1, 0, 1), glm::vec3(1, 1, 0),
            glm::vec3(0, 0, 0)};
        const glm::vec3 cmy = glm::vec3(1.0f) - glm::clamp(sep, 0.0f, 1.0f);
        const float K = std::min({cmy.x, cmy.y, cmy.z}) * m_p.black;
        glm::vec4 amount(0.0f, 0.0f, 0.0f, K);
        for (int k = 0; k < 3; ++k)
            amount[k] = K < 1.0f ? (cmy[k] - K) / (1.0f - K) : 0.0f;
        const DotShape& shape = DotShape::instance();
        glm::vec3 paper(1.0f);
        coverage = 0.0f;
        for (int i = 0; i < 4; ++i) {
            const glm::mat2& rot = state.rotation[size_t(i)];
            const glm::vec2 st = rot * ps.st;
            const glm::mat2 J = rot * ps.jacobian;
            const glm::vec2 local = st - glm::floor(st) - glm::vec2(0.5f);
            const float c = DotShape::coverage(
                glm::length(local), shape.radius_for_area(amount[i]),
                footprint({st, J}), m_p.antialias);
            paper *= glm::vec3(1.0f) - c * (glm::vec3(1.0f) - ink[size_t(i)]);
            coverage = std::max(coverage, c);
        }
        return paper;
    }

    HalftoneParams m_p;
};

} // namespace

PassInfo halftone_pass_info()
{
    PassInfo info{
        "halftone",
        "the frame so far as a four-colour CMYK print halftone (look 'print')",
        &halftone_table().defs(), [](const ParamSet& set) {
            return std::make_unique<HalftonePass>(
                halftone_table().resolve(set));
        }};
    info.on_by_default = false;
    return info;
}

} // namespace comicpass
