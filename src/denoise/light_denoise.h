// comicpass: the light passes smoothed before any threshold reads them
// (internal). A path-traced frame's light passes carry its sampling noise;
// thresholded by the shading, that noise becomes stipple that boils from
// frame to frame. This is an edge-avoiding a-trous filter (Dammertz et al.
// 2010, "Edge-avoiding a-trous wavelet transform for fast global
// illumination filtering", the spatial core of SVGF): three rounds of a
// 3x3 kernel at 1, 2 and 4 pixels, each tap kept only on the same surface
// as its centre and weighed by how far its light lies from the centre's,
// against the noise the frame was measured to have. On the same surface
// means linked all the way: each pixel on the way to the tap agrees with
// the next (background, object ID, normal, depth slope and albedo), which
// is found once a pixel for its eight neighbours and chained for the
// longer steps. A clean frame measures almost no noise, so it is left as
// it was.
#pragma once

#include <cstddef>
#include <vector>

#include "gbuffer/gbuffer.h"
#include "gbuffer/survey.h"

namespace comicpass {

class LightDenoise {
public:
    /// Rows above and below a row that its smoothed light depends on.
    static constexpr int reach = 7;
    /// What guides the filter, read when the file has it.
    static std::vector<RoleUse> guide_roles();

    /// Off.
    LightDenoise() = default;
    /// For one frame at `strength` (light.denoise; 0 is off): the noise
    /// of each light pass the survey's G-buffer holds, measured on its
    /// rows.
    LightDenoise(float strength, const GBufferSurvey& survey);

    bool on() const { return !m_planes.empty(); }
    /// The measured noise of `role`'s pass (its standard deviation as a
    /// fraction of the light), 0 when it is not smoothed.
    float noise(Role role) const;

    /// Add to `gb` the planes that keep the raw light (once per G-buffer,
    /// before anything reads it).
    void attach(GBuffer& gb);
    /// Rows [begin, end) of `gb` were just decoded: keep their raw light.
    void keep_raw(GBuffer& gb, int begin, int end) const;
    /// Replace rows [begin, end) of the light planes with the smoothed
    /// light. `gb` must hold the raw light and the guides of every row
    /// within `reach` of them (clamped to the data window); the result
    /// depends on nothing else, so it is the same however the frame is
    /// split into strips or threads.
    void smooth(GBuffer& gb, int begin, int end, int threads) const;

    /// Whether the filter's rounds go eight pixels at a time on a CPU with
    /// AVX2 (on by default), else four at a time: the same bits either
    /// way, which the tests check by turning it off.
    static bool& eight_lanes();

private:
    struct Plane {
        Role role;
        float noise;    ///< standard deviation / light
        float floor;    ///< the light below which noise is taken as constant
        size_t raw = 0; ///< the extra plane holding the raw light
    };
    /// smooth() of rows [begin, end), columns [x0, x1) from the data
    /// window's left, every plane.
    void smooth_tile(GBuffer& gb, int begin, int end, int x0, int x1) const;

    float m_strength = 0;
    std::vector<Plane> m_planes;
};

} // namespace comicpass
