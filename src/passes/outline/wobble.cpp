// comicpass: the outline's wobble: Perlin noise that moves each centre,
// fixed to the surface or to the screen.
#include "passes/outline/outline_state.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/constants.hpp>

namespace comicpass::outline {

glm::vec2 OutlineState::wobble(const SampleTile& tile, int x, int y) const
{
    if (m_p.distortion <= 0)
        return {0.0f, 0.0f};
    float nx, ny;
    if (m_p.distortion_space == NoiseSpace::Screen) {
        float u = x / m_p.distortion_scale, v = y / m_p.distortion_scale;
        nx = m_noise(u, v);
        ny = m_noise(u + 31.7f, v + 17.3f);
    } else {
        // Anchored to the surface: the noise is a function of the point's
        // position, so it moves with the object, not with the camera. UVs
        // would do too, but they stretch on thin objects and break at seams.
        const size_t i = tile.index(x, y);
        const glm::vec3 p(tile.field(SampleTile::Px)[i],
                          tile.field(SampleTile::Py)[i],
                          tile.field(SampleTile::Pz)[i]);
        const auto noise_at = [&](float f, float& ox, float& oy) {
            ox = m_noise(p[0] * f, p[1] * f, p[2] * f);
            oy = m_noise(p[0] * f + 31.7f, p[1] * f + 17.3f, p[2] * f);
        };
        const float depth = tile.field(SampleTile::Depth)[i];
        if (!m_relative_noise || !(depth > 0.0f) || !std::isfinite(depth)) {
            noise_at(m_p.distortion_frequency, nx, ny);
        } else {
            // Scale-free and still fixed to the surface: octaves of the
            // noise, 2^k features per unit, around the frequency this
            // depth asks for (2^level), weighted by a cos^2 window four
            // octaves wide (1 at the level, 1/2 an octave from it), so
            // nothing depends on the frame as a whole (as a per-frame
            // reference depth did, which swam on a dolly). A cross-fade
            // of two octaves moved each weight by a whole octave's worth
            // as the depth halved; spread over four, each moves less, and
            // a dolly changes the wobble less (Blender dolly: temporal
            // error 0.02754 -> 0.02687, against 0.02705 without wobble).
            const float level =
                std::log2(m_p.distortion_relative_frequency / depth);
            constexpr float band = 4.0f; // octaves
            float sum_x = 0.0f, sum_y = 0.0f, sum_w2 = 0.0f;
            for (int k = int(std::ceil(level - 0.5f * band));
                 float(k) < level + 0.5f * band; ++k) {
                const float c = std::cos(glm::pi<float>() * (float(k) - level) /
                                         band),
                            w = c * c;
                float ax, ay;
                noise_at(std::exp2(float(k)), ax, ay);
                sum_x += w * ax;
                sum_y += w * ay;
                sum_w2 += w * w;
            }
            // A weighted sum of independent noises keeps its amplitude.
            const float norm = 1.0f / std::sqrt(sum_w2);
            nx = sum_x * norm;
            ny = sum_y * norm;
        }
    }
    // Clamped, so the lookups stay within halo(); none where the noise is
    // not finite (a depth so small its octave's frequency overflows).
    const auto offset = [&](float n) {
        return std::isfinite(n) ? std::clamp(n, -1.0f, 1.0f) * m_p.distortion
                                : 0.0f;
    };
    return {offset(nx), offset(ny)};
}

} // namespace comicpass::outline
