// comicpass: small helpers shared by the passes (internal).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/gtc/type_ptr.hpp>
#include <glm/vec3.hpp>

#include "gbuffer/gbuffer.h"
#include "passes/pass.h"

namespace comicpass {

/// GLSL smoothstep; edge0 > edge1 gives the falling curve the paper uses.
inline float smoothstep(float edge0, float edge1, float x)
{
    float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

/// Which roles the frame a survey describes has, as a declaration's query.
inline Pass::RoleQuery has_role(const GBufferSurvey& survey)
{
    const GBuffer& header = survey.header();
    return [&header](Role role) { return header.has(role); };
}

/// Which pixels hold no geometry: coverage (alpha) below one half, or a
/// depth that renderers write for empty pixels (0 or below, +Inf, NaN, or
/// 1e9 and beyond, Blender's 1e10 included). Coverage comes first because
/// renderers filter depth: at a silhouette the edge pixels' depth is
/// averaged with the background's (towards 0, or towards 1e10), and their
/// alpha says how much of them the object covers. An opaque render (alpha
/// 1 everywhere, as Blender writes without a transparent film) leaves it to
/// the depth. Without either, every pixel counts as geometry.
class BackgroundTest {
public:
    explicit BackgroundTest(const GBuffer& gb)
        : m_gb(gb), m_depth(gb.has(Role::Depth)), m_alpha(gb.has(Role::Alpha))
    {
    }
    bool operator()(int x, int y) const
    {
        return of(m_alpha ? m_gb.at(Role::Alpha, x, y) : nullptr,
                  m_depth ? m_gb.at(Role::Depth, x, y) : nullptr);
    }
    /// The rule, from a pixel's alpha and depth (null where the file has
    /// none).
    static bool of(const float* alpha, const float* depth)
    {
        return (alpha && !(*alpha >= 0.5f)) ||
               (depth && is_background_depth(*depth));
    }

private:
    const GBuffer& m_gb;
    bool m_depth, m_alpha;
};

/// The value below which `fraction` (0..1) of `values` lie; reorders them.
/// `values` must not be empty.
inline float percentile(std::vector<float>& values, double fraction)
{
    const size_t k =
        std::min(values.size() - 1, size_t(double(values.size()) * fraction));
    std::nth_element(values.begin(), values.begin() + long(k), values.end());
    return values[k];
}

} // namespace comicpass
