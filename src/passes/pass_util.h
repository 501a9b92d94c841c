// comicpass: small helpers shared by the passes (internal).
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/gtc/type_ptr.hpp>
#include <glm/vec3.hpp>

#include <comicpass/gbuffer.h>
#include <comicpass/pass.h>

namespace comicpass {

/// GLSL smoothstep; edge0 > edge1 gives the falling curve the paper uses.
inline float smoothstep(float edge0, float edge1, float x)
{
    float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

/// Which roles the frame a survey describes has, as a declaration's query.
inline Pass::RoleQuery has_role(const FrameSurvey& survey)
{
    const GBuffer& frame = survey.header();
    return [&frame](Role role) { return frame.has(role); };
}

/// Which pixels hold no geometry: depth at infinity (or 0, which some
/// renderers write for empty pixels), or no alpha when there is no depth.
/// Without either, every pixel counts as geometry.
class BackgroundTest {
public:
    explicit BackgroundTest(const GBuffer& gb)
        : m_gb(gb), m_depth(gb.has(Role::Depth)), m_alpha(gb.has(Role::Alpha))
    {
    }
    bool operator()(int x, int y) const
    {
        if (m_depth)
            return is_background_depth(*m_gb.at(Role::Depth, x, y));
        return m_alpha && *m_gb.at(Role::Alpha, x, y) < 0.5f;
    }

private:
    const GBuffer& m_gb;
    bool m_depth, m_alpha;
};

} // namespace comicpass
