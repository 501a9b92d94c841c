// comicpass: light intensity for the shading passes.
#include <algorithm>
#include <cmath>

#include <comicpass/error.h>

#include "gbuffer/background.h"
#include "passes/common/lighting.h"
#include "util/percentile.h"
#include "util/pixel_memory.h"

namespace comicpass {

const ParamTable<LightParams>& light_table()
{
    using P = LightParams;
    static const ParamTable<P> table =
        ParamTable<P>("light")
            .choice(&P::source, "source", LightSource::Auto,
                    {"auto", "passes", "phong"},
                    "light from the renderer's direct diffuse/glossy passes, "
                    "or Phong with light.direction; auto picks passes when "
                    "the file has them")
            .formerly("shade.light")
            .vector(&P::direction, "direction", glm::vec3(0.3f, -0.5f, 0.8f),
                    "Phong: direction towards the light, in the space of "
                    "the normal pass")
            .formerly("shade.light_dir")
            .real(&P::shininess, "shininess", 32.0f, 1.0f, 10000.0f,
                  "Phong: specular exponent")
            .formerly("shade.shininess")
            .choice(&P::camera, "camera", CameraSource::Auto,
                    {"auto", "manual"},
                    "Phong specular: find the camera from the EXR header or "
                    "by fitting the position pass, or use "
                    "light.camera_position")
            .formerly("shade.camera")
            .vector(&P::camera_position, "camera_position",
                    glm::vec3(0.0f, 0.0f, 1.0f),
                    "Phong specular: camera centre when light.camera=manual")
            .formerly("shade.camera_position")
            .choice(&P::white, "white", WhitePoint::Exposure,
                    {"exposure", "percentile"},
                    "light passes are divided by a white point: fixed by "
                    "light.exposure (the same every frame: use for "
                    "sequences) or this frame's percentile of lit pixels "
                    "(stills)")
            .formerly("shade.white")
            .real(&P::exposure, "exposure", 0.0f, -20.0f, 20.0f,
                  "stops applied to the light passes (white point "
                  "2^-exposure)")
            .formerly("shade.exposure")
            .real(&P::white_percentile, "white_percentile", 95.0f, 1.0f, 100.0f,
                  "percentile of lit pixels taken as white")
            .formerly("shade.white_percentile")
            .real(&P::threshold, "threshold", 0.35f, 0.0f, 10.0f,
                  "diffuse intensity at or below which a surface is in "
                  "shadow: shade hatches it, dots leave it")
            .formerly("shade.threshold")
            .real(&P::denoise, "denoise", 1.0f, 0.0f, 4.0f,
                  "smooth the renderer's light passes along their surfaces "
                  "before any threshold reads them, so sampling noise does "
                  "not turn to stipple: the light's tolerance, in multiples "
                  "of the noise measured on the frame (0 is off; a clean "
                  "frame measures none and is left as it is)");
    return table;
}

bool Lighting::use_passes(const std::function<bool(Role)>& has,
                          bool specular) const
{
    if (m_p.source == LightSource::Passes)
        return true;
    if (m_p.source == LightSource::Phong)
        return false;
    // auto: the renderer's passes carry its shadows and light colours.
    return has(Role::DiffuseLight) && (!specular || has(Role::SpecularLight));
}

std::vector<RoleUse> Lighting::roles(bool specular,
                                     const std::function<bool(Role)>& has) const
{
    // The passes read light only as intensity: a third of the memory.
    if (use_passes(has, specular)) {
        std::vector<RoleUse> roles = {{Role::DiffuseLight, Storage::Luminance}};
        if (specular)
            roles.push_back({Role::SpecularLight, Storage::Luminance});
        // The plan adds what the light smoothing reads (its guide roles).
        return roles;
    }
    std::vector<RoleUse> roles = {{Role::Normal, Storage::Half}};
    if (specular)
        roles.push_back({Role::Position, Storage::Float});
    return roles;
}

void Lighting::prepare(const GBufferSurvey& survey, bool specular,
                       const WarningSink& warnings)
{
    const GBuffer& header = survey.header();
    m_passes = use_passes([&](Role r) { return header.has(r); }, specular);
    if (!m_passes && m_p.source == LightSource::Auto)
        warnings.warn(
            header.source,
            specular ? "no diffuse and specular light passes: lighting the "
                       "dots with "
                       "Phong from light.direction (set light.source=phong to "
                       "choose it)"
                     : "no diffuse light pass: shading with Phong from "
                       "light.direction (set light.source=phong to choose it)");
    m_light = glm::normalize(m_p.direction);
    if (m_passes) {
        if (m_p.white == WhitePoint::Exposure) {
            // Fixed: the same for every frame, so sequences never flicker.
            m_white = std::exp2(-m_p.exposure);
        } else {
            // This frame's percentile of the lit pixels of the survey rows
            // (stills only: it moves with the content).
            ScratchVector<float> lit;
            const Region& dw = header.data_window();
            lit.reserve(GBufferSurvey::sample_rows(dw).size() *
                        size_t(dw.width()));
            survey.for_each_row([&](const GBuffer& gb, int y) {
                const BackgroundTest bg(gb);
                for (int x = dw.xbegin; x < dw.xend; ++x) {
                    float l = light_intensity(gb, Role::DiffuseLight, x, y);
                    if (!bg(x, y) && l > 0)
                        lit.push_back(l);
                }
            });
            m_white = 1.0f;
            if (!lit.empty())
                m_white = std::max(
                    percentile(lit, m_p.white_percentile / 100.0), 1e-6f);
        }
        return;
    }
    if (!specular)
        return;
    if (m_p.camera == CameraSource::Manual) {
        m_camera = {m_p.camera_position, "light.camera_position", 0};
        return;
    }
    std::optional<CameraCentre> c = find_camera_centre(survey);
    if (!c)
        fail(ErrorKind::Processing,
             "{}: light.source=phong needs the camera for specular light, but "
             "the file has no worldToCamera attribute and its position pass "
             "does not fit a pinhole camera; set light.camera=manual and "
             "light.camera_position=X,Y,Z",
             header.source);
    m_camera = *c;
}

void Lighting::mark_specular_above(const GBuffer& gb, int y, int x0, int x1,
                                   float threshold, char* lit) const
{
    const float* v = gb.at(Role::SpecularLight, x0, y);
    const int n = x1 - x0;
    // The same arithmetic as specular(), without its per-pixel lookups.
    if (gb.plane(Role::SpecularLight).channels == 1) {
        for (int i = 0; i < n; ++i)
            lit[i] |= v[i] / m_white > threshold;
        return;
    }
    for (int i = 0; i < n; ++i, v += 3)
        lit[i] |= luminance(v[0], v[1], v[2]) / m_white > threshold;
}

float Lighting::phong_diffuse(const GBuffer& gb, int x, int y) const
{
    glm::vec3 n = gb.vec3(Role::Normal, x, y);
    return std::max(0.0f, glm::dot(n, m_light));
}

float Lighting::phong_specular(const GBuffer& gb, int x, int y) const
{
    glm::vec3 n = gb.vec3(Role::Normal, x, y);
    glm::vec3 p = glm::make_vec3(gb.at(Role::Position, x, y));
    if (glm::dot(n, m_light) <= 0)
        return 0.0f;
    glm::vec3 v = glm::normalize(m_camera.position - p);
    glm::vec3 r = glm::reflect(-m_light, n);
    return std::pow(std::max(0.0f, glm::dot(r, v)), m_p.shininess);
}

} // namespace comicpass
