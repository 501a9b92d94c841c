// comicpass: small helpers shared by the passes (internal).
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/gtc/type_ptr.hpp>
#include <glm/vec3.hpp>

#include <comicpass/gbuffer.h>

namespace comicpass {

/// GLSL smoothstep; edge0 > edge1 gives the falling curve the paper uses.
inline float
smoothstep(float edge0, float edge1, float x)
{
    float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

/// The sRGB decoding (display to linear) of the halftone's separation
/// space.
inline glm::vec3
srgb_decode(glm::vec3 c)
{
    for (int i = 0; i < 3; ++i)
        c[i] = c[i] <= 0.04045f ? c[i] / 12.92f
                                : std::pow((c[i] + 0.055f) / 1.055f, 2.4f);
    return c;
}

/// The sRGB encoding (linear to display), for separations made on
/// display values.
inline float
srgb_encode(float v)
{
    v = std::clamp(v, 0.0f, 1.0f);
    return v <= 0.0031308f ? 12.92f * v
                           : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

/// "Over" of a straight colour with coverage `a` onto a premultiplied pixel.
inline void
composite_over(float* rgba, const glm::vec3& color, float a)
{
    for (int c = 0; c < 3; ++c)
        rgba[c] = rgba[c] * (1.0f - a) + color[c] * a;
    rgba[3] = rgba[3] * (1.0f - a) + a;
}

/// Depth at or beyond this is the background (Blender writes 1e10).
constexpr float background_depth = 1e9f;

/// Which pixels hold no geometry: depth at infinity (or 0, which some
/// renderers write for empty pixels), or no alpha when there is no depth.
/// Without either, every pixel counts as geometry.
class BackgroundTest {
public:
    explicit BackgroundTest(const GBuffer& gb)
        : m_gb(gb)
        , m_depth(gb.has(Role::Depth))
        , m_alpha(gb.has(Role::Alpha))
    {
    }
    bool operator()(int x, int y) const
    {
        if (m_depth) {
            float z = *m_gb.at(Role::Depth, x, y);
            return z >= background_depth || z <= 0.0f;
        }
        return m_alpha && *m_gb.at(Role::Alpha, x, y) < 0.5f;
    }

private:
    const GBuffer& m_gb;
    bool m_depth, m_alpha;
};

}  // namespace comicpass
