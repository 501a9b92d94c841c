// comicpass: round dots in a unit grid cell, shared by the specular dots
// and the print halftone (internal).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/gtc/constants.hpp>

#include "passes/common/pass_util.h"

namespace comicpass {

/// Area of a dot of radius r (in cells) clipped to its unit cell.
inline float dot_area(float r)
{
    const float pi = glm::pi<float>();
    if (r <= 0.5f)
        return pi * r * r;
    r = std::min(r, 0.70710678f);
    float seg = r * r * std::acos(0.5f / r) - 0.5f * std::sqrt(r * r - 0.25f);
    return std::min(1.0f, pi * r * r - 4.0f * seg);
}

/// The radius that covers a given fraction of a cell, by table (dot_area
/// is monotonic), and a dot's coverage of a pixel.
class DotShape {
public:
    static const DotShape& instance()
    {
        static const DotShape shape;
        return shape;
    }

    float radius_for_area(float a) const
    {
        float f = std::clamp(a, 0.0f, 1.0f) * float(lut_size - 1);
        int i = std::min(int(f), lut_size - 2);
        float t = f - float(i);
        return m_radius_for_area[size_t(i)] * (1 - t) +
               m_radius_for_area[size_t(i + 1)] * t;
    }

    /// Coverage of a dot of radius r at distance `dist` from its centre,
    /// for a pixel `fw` cells wide. Dots smaller than a pixel fade to their
    /// mean area instead of flickering.
    static float coverage(float dist, float r, float fw, bool antialias)
    {
        if (r <= 0.0f)
            return 0.0f;
        if (!antialias)
            return dist < r ? 1.0f : 0.0f;
        // A dot cannot cover more of a pixel than its own area, so a
        // vanishing dot vanishes instead of leaving a half-grey pixel.
        const float area = dot_area(r);
        float edge = std::min(std::clamp(0.5f - (dist - r) / fw, 0.0f, 1.0f),
                              area / (fw * fw));
        return edge + (area - edge) * smoothstep(0.5f, 1.0f, fw);
    }

private:
    static constexpr int lut_size = 257;
    DotShape()
    {
        for (int i = 0; i < lut_size; ++i) {
            float target = float(i) / float(lut_size - 1), lo = 0,
                  hi = 0.70710678f;
            for (int it = 0; it < 40; ++it) {
                float mid = 0.5f * (lo + hi);
                (dot_area(mid) < target ? lo : hi) = mid;
            }
            m_radius_for_area[size_t(i)] = i == 0 ? 0.0f : 0.5f * (lo + hi);
        }
    }
    std::array<float, lut_size> m_radius_for_area{};
};

} // namespace comicpass
