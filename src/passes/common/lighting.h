// comicpass: the scene's light, read by the shading passes (shade, dots):
// its parameters (light.*, a group of its own, so no pass reads another
// pass's parameters) and the per-frame intensities (internal).
#pragma once

#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include <comicpass/params.h>
#include <comicpass/warnings.h>

#include "gbuffer/camera.h"
#include "gbuffer/gbuffer.h"
#include "util/luminance.h"

namespace comicpass {

enum class LightSource { Auto, Passes, Phong };
enum class WhitePoint { Exposure, Percentile };
enum class CameraSource { Auto, Manual };

struct LightParams {
    LightSource source;
    glm::vec3 direction;
    float shininess;
    CameraSource camera;
    glm::vec3 camera_position;
    WhitePoint white;
    float exposure, white_percentile;
    /// Diffuse intensity at or below which a surface is in shadow: the
    /// paper's two-tone threshold (hatched by shade, without dots).
    float threshold;
    /// Strength of the edge-aware smoothing of the light passes (0: off).
    float denoise;
};

/// The light.* parameter table.
const ParamTable<LightParams>& light_table();

/// Rec.709 luminance of a light pass pixel, which the decoder may already
/// have stored as luminance (Storage::Luminance).
inline float light_intensity(const GBuffer& gb, Role role, int x, int y)
{
    const float* v = gb.at(role, x, y);
    if (gb.plane(role).channels == 1)
        return v[0];
    return luminance(v[0], v[1], v[2]);
}

/// Diffuse and specular intensity per pixel, from the renderer's light
/// passes or from Phong with a given light, resolved once per frame.
class Lighting {
public:
    explicit Lighting(const LightParams& params) : m_p(params) {}
    /// Roles read, given what the file has: the light passes as
    /// luminance, or for Phong the normals (and positions for specular).
    std::vector<RoleUse> roles(bool specular,
                               const std::function<bool(Role)>& has) const;
    /// Resolve the light source, white point and camera for one frame; a
    /// fallback to Phong that the user did not ask for goes to `warnings`.
    void prepare(const GBufferSurvey& survey, bool specular,
                 const WarningSink& warnings);

    /// Diffuse intensity, 1 = white. (Inline: the passes read it for most
    /// pixels, and from the light passes it is a load and a divide.)
    float diffuse(const GBuffer& gb, int x, int y) const
    {
        return m_passes
                   ? light_intensity(gb, Role::DiffuseLight, x, y) / m_white
                   : phong_diffuse(gb, x, y);
    }
    /// Specular intensity, 1 = white.
    float specular(const GBuffer& gb, int x, int y) const
    {
        return m_passes
                   ? light_intensity(gb, Role::SpecularLight, x, y) / m_white
                   : phong_specular(gb, x, y);
    }

    bool uses_passes() const { return m_passes; }
    /// Whether a file with these roles has what diffuse() reads.
    bool has_diffuse(const std::function<bool(Role)>& has) const
    {
        return use_passes(has, false) ? has(Role::DiffuseLight)
                                      : has(Role::Normal);
    }
    /// lit[x - x0] = 1 where specular(gb, x, y) > threshold, for x in
    /// [x0, x1) of row y (others left as they are); from the light passes
    /// only (uses_passes()). A row at a time, for scans of many pixels.
    void mark_specular_above(const GBuffer& gb, int y, int x0, int x1,
                             float threshold, char* lit) const;

private:
    bool use_passes(const std::function<bool(Role)>& has, bool specular) const;
    float phong_diffuse(const GBuffer& gb, int x, int y) const;
    float phong_specular(const GBuffer& gb, int x, int y) const;

    LightParams m_p;
    bool m_passes = true;
    float m_white = 1.0f;
    glm::vec3 m_light{};
    CameraCentre m_camera;
};

} // namespace comicpass
