// comicpass: the coordinate field that hatching and dot patterns are laid
// out in, with its screen-space derivatives for antialiasing (internal).
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include <comicpass/params.h>
#include <comicpass/warnings.h>

#include "gbuffer/gbuffer.h"
#include "gbuffer/survey.h"
#include "util/simd4.h"

namespace comicpass {

/// uv: the paper's UV repeat (density depends on each object's UV scale);
/// screen: a constant pitch in pixels, not attached to surfaces;
/// object: attached to the surface (its UVs, else planar projections of
/// the position pass) and self-similar: two octaves of the pattern,
/// densities 2^k and 2^(k+1), blended by the continuous log2 of each
/// pixel's footprint, so the pitch on screen stays near `pitch` at any
/// distance while every octave stays fixed to the surface, and nothing is
/// chosen per frame (Benard et al., "Dynamic solid textures for real-time
/// coherent stylization", I3D 2009).
enum class PatternSpace { Uv, Screen, Object };

/// What one pass's layout parameters default to and how they are worded.
struct PatternLayoutDefaults {
    PatternSpace space;
    float density;         ///< repeats per UV unit (uv space)
    float pitch;           ///< pixels per period (screen and object spaces)
    const char* space_doc; ///< the pass's own words for its layouts
    const char* repeats;   ///< "line repeats": what density counts
    const char* period;    ///< "line period": what a pitch spans
};

/// The layout parameters every pattern pass has, declared once: `space`
/// (uv | screen | object), `density` and `pitch`, a pixel size never drawn
/// below 3 px (a mark and a gap). Used as
/// `ParamTable<P>("dots").with(pattern_layout(&P::space, ...))`.
template <class P>
auto pattern_layout(PatternSpace P::*space, float P::*density, float P::*pitch,
                    const PatternLayoutDefaults& d)
{
    return [=](ParamTable<P>& table) {
        table
            .choice(space, "space", d.space, {"uv", "screen", "object"},
                    d.space_doc)
            .real(density, "density", d.density, 0.01f, 100000.0f,
                  std::string("uv space: ") + d.repeats + " per UV unit")
            .real(pitch, "pitch", d.pitch, 1.0f, 1000.0f,
                  std::string("screen and object spaces: pixels per ") +
                      d.period)
            .pixel_size(3.0f);
    };
}

/// Pattern coordinates at a pixel: one pattern period is one unit of st.
struct PatternSample {
    glm::vec2 st;
    /// d st / d pixel: columns are the x and y derivatives.
    glm::mat2 jacobian;
};

/// The pattern at a pixel as layouts to blend: a pass evaluates its
/// pattern in each and sums the results by weight (the weights sum to 1).
/// One layout in uv and screen spaces; in object space two octaves, of
/// each of up to three planar projections without UVs.
struct PatternBlend {
    static constexpr int max_layouts = 6;
    std::array<PatternSample, max_layouts> layouts{};
    std::array<float, max_layouts> weights{};
    int count = 0;

    void add(const PatternSample& s, float weight)
    {
        layouts[size_t(count)] = s;
        weights[size_t(count)] = weight;
        ++count;
    }
};

/// Four pixels' object-space pattern before its octaves are laid out: one
/// layout on UVs, or up to three planar projections of the positions, each
/// with its coordinates at density 1, their derivatives and its weight (0
/// where a pixel does not use it), and each lane's octave: the coarser
/// octave's scale 2^k and the finer one's weight (see add_octaves()).
struct PatternOctaves4 {
    struct Layout {
        vfloat4 s, t;         ///< the coordinates
        vfloat4 ds_dx, dt_dx; ///< their change along x
        vfloat4 ds_dy, dt_dy; ///< and along y
        vfloat4 weight;
    };
    std::array<Layout, 3> layouts;
    int count = 0;
    vfloat4 coarse, fine;
};

class PatternField {
public:
    /// Which of four pixels' neighbours along x (next, previous) and y
    /// (next, previous) are on each pixel's surface.
    struct Neighbours4 {
        vbool4 right, left, below, above;
    };

    /// The roles a pattern in `space` reads when the file has them (the
    /// normal only weighs projections: half precision is plenty).
    static std::vector<RoleUse> optional_roles(PatternSpace space);

    /// `density`: repeats per UV unit (uv space); `pitch`: pixels per
    /// period (screen and object spaces). Without a UV pass, object space
    /// lays the pattern on the position pass (and says so), uv space and
    /// an object space without positions fall back to screen; each
    /// substitution is reported to `warnings`, naming `setting`
    /// ("shade.space").
    void prepare(const GBufferSurvey& survey, PatternSpace space, float density,
                 float pitch, const std::string& setting,
                 const WarningSink& warnings);
    /// Rows above and below a pixel that at() reads.
    static constexpr int halo = 1;
    PatternBlend at(const GBuffer& gb, int x, int y) const;
    /// at() of pixels x .. x + n - 1 (n <= 4) of row y into `out`, the
    /// same bits: four at a time where the field is on a UV pass in
    /// object space (the common case), else one by one.
    void at_run(const GBuffer& gb, int x, int y, int n,
                std::array<PatternBlend, 4>& out) const;
    /// Whether at_run() takes four pixels of `gb` at a time, and
    /// octaves_four() can give them: object space on a float position
    /// pass, with UVs or without.
    bool four_at_a_time(const GBuffer& gb) const;
    /// Pixels x .. x + 3 of row y, where four_at_a_time(): the blend at()
    /// gives is, per lane, for each layout of weight w > 0, with octave
    /// scale c = coarse: {st c, J c} weighted w (1 - fine), then {st 2c,
    /// J 2c} weighted w fine (the same bits).
    PatternOctaves4 octaves_four(const GBuffer& gb, int x, int y) const;

private:
    /// The two octaves of `base` (coordinates at density 1 and their
    /// derivatives) whose blend has a screen pitch near m_pitch where the
    /// surface moves `per_pixel` periods of `base` per pixel.
    void add_octaves(PatternBlend& blend, const PatternSample& base,
                     float per_pixel, float weight) const;
    /// The coarser octave's scale 2^k and the finer one's weight for a
    /// surface moving `per_pixel` density-1 periods a pixel.
    std::pair<float, float> octave(float per_pixel) const;
    using Lanes3 = std::array<vfloat4, 3>;
    /// octaves_four()'s layouts into `o` from the UVs (which pixels'
    /// neighbours are on their surface given), or from the positions `p`
    /// and their derivatives; each returns the lanes' periods per pixel.
    vfloat4 uv_layout_four(const GBuffer& gb, int x, int y, const Lanes3& p_dx,
                           const Lanes3& p_dy, const Neighbours4& neighbours,
                           PatternOctaves4& o) const;
    vfloat4 projections_four(const GBuffer& gb, int x, int y, const Lanes3& p,
                             const Lanes3& dx, const Lanes3& dy,
                             PatternOctaves4& o) const;

    PatternSpace m_space = PatternSpace::Screen;
    bool m_on_positions = false; ///< object space without UVs
    float m_density = 1, m_pitch = 1;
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
