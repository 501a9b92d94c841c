// comicpass: small helpers shared by the passes (internal).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/gtc/type_ptr.hpp>
#include <glm/vec3.hpp>

#include "gbuffer/background.h"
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

} // namespace comicpass
