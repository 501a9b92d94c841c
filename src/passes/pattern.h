// comicpass: the coordinate field that hatching and dot patterns are laid
// out in, with its screen-space derivatives for antialiasing (internal).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include <comicpass/gbuffer.h>
#include <comicpass/survey.h>
#include <comicpass/warnings.h>

namespace comicpass {

/// uv: the paper's UV repeat (density depends on each object's UV scale);
/// screen: a constant pitch in pixels, not attached to surfaces;
/// object: attached to the surface's UVs, with each object's repeat chosen
/// from its UV's screen-space scale, so all objects get the same pitch.
enum class PatternSpace { Uv, Screen, Object };

/// Pattern coordinates at a pixel: one pattern period is one unit of st.
struct PatternSample {
    glm::vec2 st;
    /// d st / d pixel: columns are the x and y derivatives.
    glm::mat2 jacobian;
};

class PatternField {
public:
    /// `density`: repeats per UV unit (uv space); `pitch`: pixels per
    /// period (screen and object spaces). Without a UV pass every space
    /// falls back to screen, and says so to `warnings`, naming `setting`
    /// ("shade.space").
    void prepare(const FrameSurvey& survey, PatternSpace space, float density,
                 float pitch, const std::string& setting,
                 const WarningSink& warnings);
    /// Rows above and below a pixel that at() reads.
    static constexpr int halo = 1;
    PatternSample at(const GBuffer& gb, int x, int y) const;

private:
    glm::vec2 uv_derivative(const GBuffer& gb, int x, int y, int axis) const;
    float object_density(float id) const;

    PatternSpace m_space = PatternSpace::Screen;
    float m_density = 1, m_pitch = 1;
    bool m_has_ids = false;
    std::vector<std::pair<float, float>> m_object_density; // sorted by id
    float m_frame_density = 1;
};

/// Pixel footprint of a pattern sample, in periods: how much st changes
/// across one pixel, for box-filter antialiasing.
inline float footprint(const PatternSample& s)
{
    return std::max(
        1e-4f,
        std::max(std::abs(s.jacobian[0][0]) + std::abs(s.jacobian[1][0]),
                 std::abs(s.jacobian[0][1]) + std::abs(s.jacobian[1][1])));
}

} // namespace comicpass
