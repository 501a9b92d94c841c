// comicpass: the outline per frame: what prepare() resolves from the
// frame's header and survey (relative units, positions rebuilt from depth).
#include "passes/outline/outline_state.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Imath/ImathMatrix.h>
#include <fmt/format.h>
#include <glm/gtc/constants.hpp>

#include "gbuffer/camera.h"
#include "util/percentile.h"
#include "util/pixel_memory.h"

namespace comicpass::outline {

void OutlineState::prepare(const GBufferSurvey& survey,
                           const PrepareContext& context)
{
    const GBuffer& gb = survey.header();
    m_has_depth = gb.has(Role::Depth);
    m_units = {m_p.near, m_p.far, m_p.min_distance, m_p.max_distance};
    if (m_p.units == DistanceUnits::Relative)
        resolve_relative_units(survey, *context.warnings);
    m_has_normal = gb.has(Role::Normal);
    m_has_object = gb.has(Role::ObjectId) && m_p.object_weight > 0;
    m_has_material = gb.has(Role::MaterialId) && m_p.material_weight > 0;
    // Near objects get up to twice the width; the kernel covers that.
    m_max_width_factor = (m_p.depth_adaptive && m_has_depth) ? 2.0f : 1.0f;
    m_log_depth_range = std::log(m_units.far / m_units.near);
    m_taps = outline_taps(m_p, m_has_depth);
    // A line as wide as at the near depth, the light's widest: its taps
    // are nearer than its reach and fringe.
    const float short_width =
        m_p.radius * (m_p.light_weight > 0.0f
                          ? light_width_factor(0.0f, m_p.light_weight)
                          : 1.0f);
    m_short_reach = std::max(
        0, int(std::ceil(short_width + line_fringe(m_p.antialias))) - 1);
    const float deg = glm::pi<float>() / 180.0f;
    m_cos_min_crease = std::cos(m_p.min_crease * deg);
    m_cos_max_crease =
        std::cos(std::max(m_p.max_crease, m_p.min_crease + 0.01f) * deg);
    m_color = context.param_color(m_p.ink_color);
    // Boiling re-seeds per block of frames: a function of the frame number
    // only, so any frame renders the same alone or in a sequence.
    uint32_t seed = uint32_t(m_p.seed);
    if (m_p.boil > 0)
        seed += uint32_t(std::max(0, gb.frame_number) / m_p.boil) * 7919u;
    m_noise = PerlinNoise(seed);
    if (m_p.ink_mode == InkMode::Darken && !gb.has(Role::Albedo))
        context.warnings->warn(
            gb.source, "outline.ink_mode=darken needs the albedo pass, "
                       "which the file lacks; inking with outline.ink_color "
                       "instead");
    // The light's own fallbacks are the shading's to report; without light
    // passes or normals, lines keep one width.
    m_light_weighted =
        m_p.light_weight > 0 &&
        m_light.has_diffuse([&](Role role) { return gb.has(role); });
    if (m_light_weighted) {
        const WarningList said_by_the_shading;
        m_light.prepare(survey, false, said_by_the_shading);
    }
    warn_missing_normals(gb, *context.warnings);
    m_rebuild = !gb.has(Role::Position);
    if (m_rebuild)
        prepare_rebuild(gb, *context.warnings);
    prepare_contours(survey, *context.warnings);
    warn_flooding_ids(survey, *context.warnings);
}

// Without a normal pass, what the outline does without, in one warning:
// only what the look asked for.
void OutlineState::warn_missing_normals(const GBuffer& gb,
                                        const WarningSink& warnings) const
{
    if (m_has_normal)
        return;
    std::vector<std::string> lost;
    if (m_p.normal_weight > 0)
        lost.push_back("draws no crease lines");
    if (m_p.metric == EdgeMetric::Plane)
        lost.push_back("measures plain distance (outline.metric=distance)");
    if (m_p.contour_weight > 0)
        lost.push_back("draws no inner contours (outline.contour_weight)");
    if (m_p.light_weight > 0 && !m_light_weighted)
        lost.push_back("has no light to weigh its lines by "
                       "(outline.light_weight)");
    if (lost.empty())
        return;
    std::string what = lost[0];
    for (size_t i = 1; i < lost.size(); ++i)
        what += (i + 1 == lost.size() ? " and " : ", ") + lost[i];
    warnings.warn(gb.source, "the file has no normal pass, so the outline " +
                                 what + "; enable the normal pass for " +
                                 (lost.size() > 1 ? "all" : "it"));
}

// Inner contours need n . v: normals in the space of the positions, and
// the camera's centre there (the origin for positions rebuilt from depth,
// which are in camera space).
void OutlineState::prepare_contours(const GBufferSurvey& survey,
                                    const WarningSink& warnings)
{
    const GBuffer& gb = survey.header();
    m_contours = false;
    if (m_p.contour_weight <= 0 || !m_has_normal)
        return;
    const Space positions = m_rebuild ? Space::Camera : gb.position_space;
    if (positions != gb.normal_space) {
        warnings.warn(gb.source,
                      "the normal and position passes are in different "
                      "spaces, so the outline cannot tell where a surface "
                      "turns away from the camera: no inner contours "
                      "(outline.contour_weight)");
        return;
    }
    if (m_rebuild) {
        m_eye = glm::vec3(0.0f);
        m_contours = true;
        return;
    }
    const std::optional<CameraCentre> camera = find_camera_centre(survey);
    if (!camera) {
        warnings.warn(gb.source,
                      "no camera in the header and the position pass fits "
                      "none, so the outline cannot tell where a surface "
                      "turns away from the camera: no inner contours "
                      "(outline.contour_weight)");
        return;
    }
    m_eye = camera->position;
    m_contours = true;
}

// An ID pass whose IDs change between neighbouring pixels almost
// everywhere (filtered, resized without rounding, a per-pixel random
// value) turns the frame to ink: each change is a line at least a pixel
// wide. Estimated on the survey's rows, over the surfaces (a silhouette is
// drawn whatever the IDs): the share of surface pixels whose ID differs
// from a surface neighbour's to the right or below, both known. Objects
// as small as a crowd's figures at 320 pixels give 10% or less.
void OutlineState::warn_flooding_ids(const GBufferSurvey& survey,
                                     const WarningSink& warnings) const
{
    const Region& dw = survey.header().data_window();
    const struct {
        Role role;
        bool used;
        const char* kind;
    } kinds[] = {{Role::ObjectId, m_has_object, "object-ID"},
                 {Role::MaterialId, m_has_material, "material-ID"}};
    for (const auto& k : kinds) {
        if (!k.used)
            continue;
        size_t inked = 0, unknown = 0, total = 0;
        survey.for_each_row([&](const GBuffer& gb, int y) {
            const BackgroundTest background(gb);
            // The ID of a surface pixel; NaN (not known) elsewhere.
            const auto id = [&](int x, int r) {
                if (x >= dw.xend || r >= dw.yend || background(x, r))
                    return std::numeric_limits<float>::quiet_NaN();
                return *gb.at(k.role, x, r);
            };
            const auto differ = [](float a, float b) {
                return a == a && b == b && a != b;
            };
            for (int x = dw.xbegin; x < dw.xend; ++x) {
                if (background(x, y))
                    continue;
                const float here = id(x, y);
                unknown += here != here;
                inked +=
                    differ(here, id(x + 1, y)) || differ(here, id(x, y + 1));
                ++total;
            }
        });
        const GBuffer& gb = survey.header();
        // An index pass's values between two indices (round_index_ids()):
        // no ID line there, which a resized pass's user should know.
        if (unknown * 200 > total)
            warnings.warn(
                gb.source,
                fmt::format("{:.1f}% of the surface pixels of {} lie between "
                            "two indices, as in a resized or filtered index "
                            "pass: they draw no {} lines, so position and "
                            "normal steps draw the edges there",
                            100.0 * double(unknown) / double(total),
                            gb.plane(k.role).source_channels, k.kind));
        if (total == 0 || inked * 4 <= total)
            continue;
        warnings.warn(
            gb.source,
            fmt::format("{} edges alone would ink at least {:.0f}% of the "
                        "surfaces: the IDs of {} change between neighbouring "
                        "pixels "
                        "almost everywhere, as a filtered ID pass's do; "
                        "render it unfiltered, or set outline.{}_weight=0 "
                        "to draw no lines from it",
                        k.kind, 100.0 * double(inked) / double(total),
                        gb.plane(k.role).source_channels,
                        k.role == Role::ObjectId ? "object" : "material"));
    }
}

/// The depth nearer than which a tenth of the surfaces in the survey's rows
/// lie: the scene's scale, as the frame shows it. 0 when they show none.
static float near_surface_depth(const GBufferSurvey& survey)
{
    ScratchVector<float> depths;
    const Region& dw = survey.header().data_window();
    depths.reserve(GBufferSurvey::sample_rows(dw).size() * size_t(dw.width()));
    survey.for_each_row([&](const GBuffer& gb, int y) {
        const BackgroundTest background(gb);
        for (int x = dw.xbegin; x < dw.xend; ++x)
            if (!background(x, y))
                depths.push_back(*gb.at(Role::Depth, x, y));
    });
    return depths.empty() ? 0.0f : percentile(depths, 0.1);
}

void OutlineState::resolve_relative_units(const GBufferSurvey& survey,
                                          const WarningSink& warnings)
{
    const GBuffer& gb = survey.header();
    if (!gb.has(Role::Depth)) {
        warnings.warn(gb.source,
                      "outline.units=relative measures distances against "
                      "the depth pass, which the file lacks; using "
                      "outline.min_distance and max_distance in scene units");
        return;
    }
    // The scene's scale is the frame's own: the depth of its near surfaces
    // (a low percentile: a near subject keeps its full-width lines however
    // much floor or sky lies behind it). 1 for a frame of background only,
    // where nothing is drawn.
    float reference = near_surface_depth(survey);
    if (!(reference > 0.0f))
        reference = 1.0f;
    m_units.near = m_p.near_depth * reference;
    m_units.far = m_p.far_depth * reference;
    m_relative_noise = true; // per pixel, from its depth
    // Depth-adaptive thresholds are fractions of each pixel's depth; fixed
    // ones, the same for every pixel, are those of the near depth.
    m_relative_gaps = m_p.depth_adaptive;
    m_units.min_distance = m_p.min_gap * m_units.near;
    m_units.max_distance = m_p.max_gap * m_units.near;
}

void OutlineState::prepare_rebuild(const GBuffer& gb,
                                   const WarningSink& warnings)
{
    // The field of view comes from the EXR camera matrices when present.
    float tan_half = std::tan(m_p.fov * glm::pi<float>() / 360.0f);
    const std::optional<Imath::M44f> w2c = header_matrix(gb, {"worldToCamera"});
    const std::optional<Imath::M44f> w2s =
        header_matrix(gb, {"worldToNDC", "worldToScreen"});
    bool from_header = false;
    if (w2c && w2s) {
        Imath::M44f cam_to_screen = w2c->inverse() * *w2s;
        from_header = std::abs(cam_to_screen[0][0]) > 1e-6f;
        if (from_header)
            tan_half = 1.0f / std::abs(cam_to_screen[0][0]);
    }
    if (!from_header)
        warnings.warn(
            gb.source,
            fmt::format(
                "no position pass and no camera matrices in the header: "
                "rebuilding positions from depth with outline.fov={} degrees",
                m_p.fov));
    const Region& full = gb.display_window();
    m_centre_x = full.xbegin + full.width() * 0.5f;
    m_centre_y = full.ybegin + full.height() * 0.5f;
    m_depth_to_camera = tan_half / (full.width() * 0.5f);
}

} // namespace comicpass::outline
