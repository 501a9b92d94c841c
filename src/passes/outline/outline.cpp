// comicpass: the outline pass. Paper section II: the maximum position
// difference over a neighbourhood, through a smoothstep, is the alpha of the
// outline colour. On top of the paper: a round kernel, coverage-weighted
// antialiasing, depth-adaptive width and thresholds, lines kept on the near
// side of an edge (no ghosts), normal-crease and ID edges, albedo-darkened
// ink, and Perlin distortion anchored to the surface. This file holds the
// parameter table and the pass; the frame's work is in outline_state.h.
#include "passes/outline/outline_state.h"

#include <comicpass/error.h>

namespace comicpass::outline {

// A declaration table, one entry per parameter (type, default, range, doc):
// longer than a function is held to, as the one place each is declared.
const ParamTable<OutlineParams>& outline_table()
{
    using P = OutlineParams;
    static const ParamTable<P> table =
        ParamTable<P>("outline")
            .real(&P::radius, "radius", 2.0f, 0.0f, 32.0f,
                  "neighbourhood radius in pixels (the line width)")
            .pixel_size(1.0f)
            .real(&P::min_radius, "min_radius", 1.0f, 0.0f, 32.0f,
                  "depth-adaptive lines never get thinner than this (a "
                  "1 px line stays solid rather than fading out)")
            .pixel_size(1.0f)
            .choice(&P::kernel, "kernel", KernelShape::Circle,
                    {"square", "circle"},
                    "neighbourhood shape; the paper's square gives jagged "
                    "diagonals")
            .choice(&P::metric, "metric", EdgeMetric::Plane,
                    {"distance", "plane"},
                    "position difference: plain distance (paper), or "
                    "distance off the tangent planes, which ignores "
                    "surfaces seen at grazing angles")
            .choice(&P::units, "units", DistanceUnits::Relative,
                    {"relative", "scene"},
                    "distances relative to the frame's own depth (the same "
                    "lines whether the scene is in metres, centimetres or "
                    "millimetres), or in scene units (min_distance, "
                    "max_distance, near, far, distortion_frequency)")
            .real(&P::min_gap, "min_gap", 0.008f, 0.0f, 10.0f,
                  "units=relative: position difference, as a fraction of "
                  "the depth, where the line starts")
            .real(&P::max_gap, "max_gap", 0.024f, 0.0f, 10.0f,
                  "units=relative: position difference, as a fraction of "
                  "the depth, where the line is fully opaque")
            .real(&P::near_depth, "near_depth", 0.7f, 1e-4f, 1e4f,
                  "units=relative: depth at which lines have their full "
                  "width, as a multiple of the frame's near-surface depth "
                  "(the depth of the nearest tenth of its surfaces)")
            .real(&P::far_depth, "far_depth", 14.0f, 1e-4f, 1e4f,
                  "units=relative: depth at which lines have far_width, as "
                  "a multiple of the frame's near-surface depth")
            .real(&P::min_distance, "min_distance", 0.04f, 0.0f, 1e6f,
                  "units=scene: position difference (scene units) where "
                  "the line starts")
            .real(&P::max_distance, "max_distance", 0.12f, 0.0f, 1e6f,
                  "units=scene: position difference (scene units) where "
                  "the line is fully opaque")
            .choice(&P::side, "side", LineSide::Near, {"near", "both"},
                    "draw on the near side of a depth edge only (no ghost "
                    "lines) or on both sides (paper)")
            .flag(&P::antialias, "antialias", true,
                  "coverage-weighted line edges instead of hard pixels")
            .flag(&P::despeckle, "despeckle", true,
                  "drop isolated line pixels with no inked neighbour")
            .flag(&P::depth_adaptive, "depth_adaptive", true,
                  "thinner lines with depth (and with units=scene, larger "
                  "thresholds between near and far)")
            .real(&P::near, "near", 5.0f, 1e-4f, 1e7f,
                  "units=scene: depth (scene units) at which width and "
                  "thresholds are as given")
            .real(&P::far, "far", 100.0f, 1e-4f, 1e7f,
                  "units=scene: depth beyond which width and thresholds "
                  "stop changing")
            .real(&P::far_width, "far_width", 0.5f, 0.0f, 1.0f,
                  "line width at the far depth, as a fraction of radius")
            .real(&P::normal_weight, "normal_weight", 1.0f, 0.0f, 1.0f,
                  "opacity of lines at normal creases (0 turns them off)")
            .real(&P::min_crease, "min_crease", 35.0f, 0.0f, 180.0f,
                  "angle between neighbouring normals (degrees) where a "
                  "crease line starts")
            .formerly("outline.crease_min")
            .real(&P::max_crease, "max_crease", 60.0f, 0.0f, 180.0f,
                  "angle (degrees) where a crease line is fully opaque")
            .formerly("outline.crease_max")
            .real(&P::object_weight, "object_weight", 1.0f, 0.0f, 1.0f,
                  "opacity of lines at object-ID boundaries")
            .real(&P::material_weight, "material_weight", 0.0f, 0.0f, 1.0f,
                  "opacity of lines at material-ID boundaries")
            .color(&P::ink_color, "ink_color", glm::vec3(0.0f),
                   "line ink (static ink mode), as shade.ink_color")
            .formerly("outline.color")
            .choice(&P::ink_mode, "ink_mode", InkMode::Static,
                    {"static", "darken"},
                    "a fixed ink colour, or a darker variant of the "
                    "surface albedo (Lettier), as shade.ink_mode")
            .formerly("outline.color_mode")
            .choice(&P::style, "style", LineStyle::Field, {"field", "strokes"},
                    "lines as a field of ink over the pixels near an edge, "
                    "or as brushed strokes chained along the edges: "
                    "tapered at free ends, thinner inside a shape and where "
                    "the surface turns away, the width varying along them "
                    "(stroke.*; the frame is held whole to draw them; the "
                    "static ink colour)")
            .real(&P::darken, "darken", 0.3f, 0.0f, 1.0f,
                  "albedo multiplier of the darken ink mode")
            .real(&P::opacity, "opacity", 1.0f, 0.0f, 1.0f,
                  "overall line opacity")
            .real(&P::distortion, "distortion", 0.0f, 0.0f, 64.0f,
                  "Perlin wobble of the lookups, in pixels (0 is off)")
            .pixel_size()
            .real(&P::distortion_scale, "distortion_scale", 24.0f, 0.1f, 1e4f,
                  "screen space: size of a noise feature in pixels")
            .pixel_size()
            .real(&P::distortion_frequency, "distortion_frequency", 2.0f, 1e-4f,
                  1e4f,
                  "surface space, units=scene: noise features per scene "
                  "unit")
            .real(&P::distortion_relative_frequency,
                  "distortion_relative_frequency", 16.0f, 1e-4f, 1e5f,
                  "surface space, units=relative: noise features per unit "
                  "of each pixel's own depth, in octaves fixed to the "
                  "surface (the same feature size on screen at any "
                  "distance)")
            .choice(&P::distortion_space, "distortion_space",
                    NoiseSpace::Surface, {"screen", "surface"},
                    "noise from pixel coordinates (paper; swims when the "
                    "camera moves) or from the surface position (sticks "
                    "to objects)")
            .integer(&P::seed, "seed", 0, 0, 1 << 30, "noise seed")
            .integer(&P::boil, "boil", 0, 0, 10000,
                     "re-seed the noise every N frames for a hand-drawn "
                     "boil (0 is stable)")
            .real(&P::fov, "fov", 39.6f, 1.0f, 179.0f,
                  "horizontal field of view (degrees) for rebuilding "
                  "positions from depth when the file has no camera "
                  "matrix")
            .real(&P::light_weight, "light_weight", 1.0f, 0.0f, 1.0f,
                  "line weight from the light the shading reads, as an "
                  "inker weighs the side away from the light: up to 1.5x "
                  "as wide in shadow and 0.6x in full light at 1 (0 is the "
                  "same width everywhere)")
            .real(&P::contour_weight, "contour_weight", 1.0f, 0.0f, 1.0f,
                  "opacity of inner occluding contours: where the surface "
                  "turns away from the camera over a depth step too small "
                  "for a position line (an ear's rim, a cheek over the "
                  "jaw, a fold of cloth); 0 turns them off");
    return table;
}

namespace {

class OutlinePass final : public Pass {
public:
    OutlinePass(const OutlineParams& params, const LightParams& light)
        : m_p(params), m_light(light)
    {
        if (m_p.max_distance < m_p.min_distance)
            fail(ErrorKind::Usage,
                 "outline.max_distance ({}) is below outline.min_distance "
                 "({}); expected "
                 "min_distance <= max_distance",
                 m_p.max_distance, m_p.min_distance);
        if (m_p.far < m_p.near)
            fail(ErrorKind::Usage,
                 "outline.far ({}) is below outline.near ({}); expected near "
                 "<= far",
                 m_p.far, m_p.near);
        if (m_p.max_gap < m_p.min_gap)
            fail(ErrorKind::Usage,
                 "outline.max_gap ({}) is below outline.min_gap ({}); "
                 "expected min_gap <= max_gap",
                 m_p.max_gap, m_p.min_gap);
        if (m_p.far_depth < m_p.near_depth)
            fail(ErrorKind::Usage,
                 "outline.far_depth ({}) is below outline.near_depth ({}); "
                 "expected near_depth <= far_depth",
                 m_p.far_depth, m_p.near_depth);
    }

    PassDeclaration declare(const RoleQuery& has) const override
    {
        PassDeclaration d;
        // Position, or depth to rebuild it from (the paper's proposed
        // optimisation).
        d.roles.push_back({!has(Role::Position) && has(Role::Depth)
                               ? Role::Depth
                               : Role::Position});
        d.use_if_present({Role::Depth, Role::Alpha});
        if (m_p.metric == EdgeMetric::Plane || m_p.normal_weight > 0)
            d.use_if_present({Role::Normal}, Storage::Half);
        if (m_p.object_weight > 0)
            d.use_if_present({Role::ObjectId});
        if (m_p.material_weight > 0)
            d.use_if_present({Role::MaterialId});
        if (m_p.ink_mode == InkMode::Darken)
            d.use_if_present({Role::Albedo}, Storage::Half);
        // Lines are weighed by the light when there is one to read.
        if (m_p.light_weight > 0)
            for (RoleUse use : Lighting(m_light).roles(false, has)) {
                use.required = false;
                d.roles.push_back(use);
            }
        // The taps around the (distorted) centre, plus the despeckle ring.
        d.halo_rows = tap_reach(outline_taps(m_p, has(Role::Depth))) +
                      wobble_reach(m_p) + (m_p.despeckle ? 1 : 0);
        d.blend = Blend::Over;
        return d;
    }

    std::unique_ptr<PassState>
    prepare(const GBufferSurvey& survey,
            const PrepareContext& context) const override
    {
        auto frame = std::make_unique<OutlineState>(m_p, m_light);
        frame->prepare(survey, context);
        return frame;
    }

    void run(const RunContext& context, const PaintTarget& target,
             const Region& roi) const override
    {
        state_as<OutlineState>(context.state)
            .run(context.gbuffer, target, roi, context.scratch);
    }

private:
    OutlineParams m_p;
    LightParams m_light;
};

} // namespace

} // namespace comicpass::outline

namespace comicpass {

PassInfo outline_pass_info()
{
    return {"outline",
            "ink lines at position, normal-crease and ID edges (paper II)",
            &outline::outline_table().defs(), [](const ParamSet& set) {
                return std::make_unique<outline::OutlinePass>(
                    outline::outline_table().resolve(set),
                    light_table().resolve(set));
            }};
}

} // namespace comicpass
