// comicpass: the outline pass. Paper section II: the maximum position
// difference over a neighbourhood, through a smoothstep, is the alpha of the
// outline colour. On top of the paper: a round kernel, coverage-weighted
// antialiasing, depth-adaptive width and thresholds, lines kept on the near
// side of an edge (no ghosts), normal-crease and ID edges, albedo-darkened
// ink, and Perlin distortion anchored to the surface.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Imath/ImathMatrix.h>
#include <OpenImageIO/simd.h>
#include <glm/glm.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <comicpass/error.h>

#include "gbuffer/camera.h"
#include "passes/common/noise.h"
#include "passes/common/taps.h"

#include "passes/common/pass_util.h"

namespace comicpass {

namespace {

enum class EdgeMetric { Distance, Plane };
enum class LineSide { Near, Both };
enum class InkMode { Static, Darken };
enum class NoiseSpace { Screen, Surface };
enum class DistanceUnits { Relative, Scene };

struct OutlineParams {
    float radius, min_radius;
    KernelShape kernel;
    EdgeMetric metric;
    DistanceUnits units;
    float min_gap, max_gap, near_depth, far_depth;
    float min_distance, max_distance;
    LineSide side;
    bool antialias, despeckle;
    bool depth_adaptive;
    float near, far, far_width;
    float normal_weight, crease_min, crease_max;
    float object_weight, material_weight;
    glm::vec3 color;
    InkMode color_mode;
    float darken;
    float opacity;
    float distortion, distortion_scale, distortion_frequency,
        distortion_relative_frequency;
    NoiseSpace distortion_space;
    int seed, boil;
    float fov;
};

const ParamTable<OutlineParams>& outline_table()
{
    using P = OutlineParams;
    static const ParamTable<P> table =
        ParamTable<P>("outline")
            .real(&P::radius, "radius", 2.0f, 0.0f, 32.0f,
                  "neighbourhood radius in pixels (the line width)")
            .pixel_size()
            .real(&P::min_radius, "min_radius", 1.0f, 0.0f, 32.0f,
                  "depth-adaptive lines never get thinner than this (a "
                  "1 px line stays solid rather than fading out)")
            .pixel_size()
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
            .real(&P::crease_min, "crease_min", 35.0f, 0.0f, 180.0f,
                  "angle between neighbouring normals (degrees) where a "
                  "crease line starts")
            .real(&P::crease_max, "crease_max", 60.0f, 0.0f, 180.0f,
                  "angle (degrees) where a crease line is fully opaque")
            .real(&P::object_weight, "object_weight", 1.0f, 0.0f, 1.0f,
                  "opacity of lines at object-ID boundaries")
            .real(&P::material_weight, "material_weight", 0.0f, 0.0f, 1.0f,
                  "opacity of lines at material-ID boundaries")
            .color(&P::color, "color", glm::vec3(0.0f),
                   "ink colour (static colour mode)")
            .choice(&P::color_mode, "color_mode", InkMode::Static,
                    {"static", "darken"},
                    "a fixed ink colour, or a darker variant of the "
                    "surface albedo (Lettier)")
            .real(&P::darken, "darken", 0.3f, 0.0f, 1.0f,
                  "albedo multiplier of the darken colour mode")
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
                  "matrix");
    return table;
}

/// How far past the line's reach a neighbour still inks a pixel. A
/// neighbour at centre distance d across an edge puts the edge d - 1/2
/// from the pixel's centre, and a line `reach` wide on the pixel's side
/// covers min(1, reach + 1 - d) of it (antialiased), or all of it when its
/// centre is within reach (d <= reach + 1/2): so a line of any width, a
/// sub-pixel one too, inks `reach` pixels across, and a frame at half the
/// resolution has half the width where the full one had its all.
float line_fringe(bool antialias) { return antialias ? 1.0f : 0.5f; }

/// The taps of the outline kernel: wide enough for depth-adaptive lines,
/// which are up to twice as wide on near objects.
std::vector<Tap> outline_taps(const OutlineParams& p, bool has_depth)
{
    const float width_factor = (p.depth_adaptive && has_depth) ? 2.0f : 1.0f;
    return make_taps(p.kernel, p.radius * width_factor,
                     line_fringe(p.antialias));
}

/// How far (whole pixels, x or y) the wobble moves a centre, with the
/// pixel after it that the bilinear lookup reads.
int wobble_reach(const OutlineParams& p)
{
    return p.distortion > 0 ? int(std::ceil(p.distortion)) + 1 : 0;
}

/// The farthest a tap reaches from its centre, in x or y.
int tap_reach(const std::vector<Tap>& taps)
{
    int reach = 0;
    for (const Tap& tap : taps)
        reach = std::max({reach, std::abs(tap.dx), std::abs(tap.dy)});
    return reach;
}

/// The outline of one frame: the parameters with everything prepare()
/// resolved from the frame's header and survey.
class OutlineFrame final : public PassState {
public:
    explicit OutlineFrame(const OutlineParams& params) : m_p(params) {}

    void prepare(const FrameSurvey& survey, const PrepareContext& context);
    void run(const GBuffer& gb, const PaintTarget& target, const Region& roi,
             Scratch& scratch) const;

private:
    /// What the edge test reads of every pixel of a tile and of the taps'
    /// reach around it, gathered once, one plane per field: a tap then
    /// reads four neighbouring pixels' values with one load per field, and
    /// half normals are converted once, not once per tap. Coordinates
    /// outside the data window hold the clamped edge pixel's values, so taps
    /// need no clamping.
    struct SampleTile {
        enum Field {
            Px,
            Py,
            Pz,
            Depth,
            Nx,
            Ny,
            Nz,
            Object,
            Material,
            Background,
            fields
        };
        std::vector<float> values; ///< `fields` planes of stride * rows
        std::vector<int> columns;  ///< gather()'s
        int x0 = 0, y0 = 0, stride = 0;
        size_t plane = 0;
        size_t index(int x, int y) const
        {
            return size_t(y - y0) * size_t(stride) + size_t(x - x0);
        }
        const float* field(Field f) const
        {
            return values.data() + size_t(f) * plane;
        }
    };
    /// A region's buffers, the scheduler's (Scratch::get): they stay
    /// allocated from region to region.
    struct OutlineScratch {
        std::vector<float> alpha;
        std::vector<int> tap_offsets;
        SampleTile tile;
        /// quiet_limits(): per group of four centres, per row.
        std::vector<float> quiet;
        std::vector<float> derived, column, window, extremes, prefix, suffix;
    };
    /// Where the line's thresholds and width stand at a centre pixel.
    struct CentreSetup {
        bool empty; ///< background on the near side: no line at all
        float reach, lo, hi;
    };
    /// No line: its reach of 0 gives every tap a weight of 0.
    static constexpr CentreSetup no_line{true, 0, 0, 0};
    void gather(const GBuffer& gb, const Region& area, SampleTile& tile) const;
    /// The centre's thresholds (its reach left 0: centre_reach(), dearer,
    /// is only needed once a tap is to be read).
    CentreSetup centre_setup(const SampleTile& tile, size_t centre) const;
    float centre_reach(const SampleTile& tile, size_t centre) const;
    /// For each group of four side-by-side centres (x = the tile's first
    /// centre column + 4 g, rows [y0, y1)) whose taps all reach less than
    /// `reach` pixels on each axis: a distance below which every tap's
    /// position difference is sure to lie, when no tap can meet anything
    /// else that inks (background, another ID, a crease, a non-finite
    /// value); +inf when one might. A group whose centres' line starts
    /// beyond it gets no line, without a tap being read.
    void quiet_limits(const SampleTile& tile, int reach, int y0, int y1,
                      int groups, OutlineScratch& scratch) const;
    /// The line alpha at four centre pixels (tile indices); `lanes` of
    /// them are in the frame. `contiguous`: the centres are side by side.
    /// `quiet_below`: quiet_limits()'s bound for them (+inf for none).
    OIIO::simd::vfloat4 line_alpha4(const SampleTile& tile,
                                    const std::vector<int>& tap_offsets,
                                    const size_t centre[4], bool contiguous,
                                    int lanes, float quiet_below) const;
    /// The line alpha of the four pixels (x .. x+3, y): at the pixels, or
    /// with the wobble at the points the noise moves them to, bilinear
    /// between the four pixels around each point, so a line moves
    /// smoothly as the noise does, not a whole pixel at a time.
    OIIO::simd::vfloat4 pixel_alpha4(const GBuffer& gb, const SampleTile& tile,
                                     const std::vector<int>& tap_offsets, int x,
                                     int y, int lanes, float quiet_below) const;
    /// How far the wobble moves the centre (x, y): an offset of at most
    /// outline.distortion pixels on each axis.
    glm::vec2 wobble(const SampleTile& tile, int x, int y) const;
    glm::vec3 position(const GBuffer& gb, int x, int y) const
    {
        if (!m_rebuild)
            return glm::make_vec3(gb.at(Role::Position, x, y));
        // Camera space from depth: x = ndc_x * tan(fov/2) * z.
        const float z = *gb.at(Role::Depth, x, y);
        if (is_background_depth(z))
            return glm::vec3(0.0f);
        return {(x + 0.5f - m_centre_x) * m_depth_to_camera * z,
                -(y + 0.5f - m_centre_y) * m_depth_to_camera * z, -z};
    }
    void prepare_rebuild(const GBuffer& frame, const WarningSink& warnings);
    /// Resolve the scene-unit distances of units=relative from the frame.
    void resolve_relative_units(const FrameSurvey& survey,
                                const WarningSink& warnings);

    OutlineParams m_p;
    // Resolved in prepare().
    std::vector<Tap> m_taps;
    // Positions rebuilt from depth when the file has none.
    bool m_rebuild = false;
    float m_centre_x = 0, m_centre_y = 0, m_depth_to_camera = 0;
    PerlinNoise m_noise;
    glm::vec3 m_color{};
    float m_cos_crease_min = 1, m_cos_crease_max = 1;
    bool m_has_depth = false, m_has_normal = false, m_has_object = false,
         m_has_material = false;
    float m_max_width_factor = 1;
    float m_log_depth_range = 0; ///< log(far / near)
    /// Thresholds are min_gap and max_gap times each pixel's depth.
    bool m_relative_gaps = false;
    bool m_relative_noise = false; ///< surface noise frequency from depth
};

void OutlineFrame::prepare(const FrameSurvey& survey,
                           const PrepareContext& context)
{
    const GBuffer& gb = survey.header();
    m_has_depth = gb.has(Role::Depth);
    if (m_p.units == DistanceUnits::Relative)
        resolve_relative_units(survey, *context.warnings);
    m_has_normal = gb.has(Role::Normal);
    if (!m_has_normal &&
        (m_p.normal_weight > 0 || m_p.metric == EdgeMetric::Plane))
        context.warnings->warn(
            gb.source,
            "the file has no normal pass, so the outline draws no crease "
            "lines and measures plain distance (outline.metric=distance); "
            "enable the normal pass for both");
    m_has_object = gb.has(Role::ObjectId) && m_p.object_weight > 0;
    m_has_material = gb.has(Role::MaterialId) && m_p.material_weight > 0;
    // Near objects get up to twice the width; the kernel covers that.
    m_max_width_factor = (m_p.depth_adaptive && m_has_depth) ? 2.0f : 1.0f;
    m_log_depth_range = std::log(m_p.far / m_p.near);
    m_taps = outline_taps(m_p, m_has_depth);
    const float deg = glm::pi<float>() / 180.0f;
    m_cos_crease_min = std::cos(m_p.crease_min * deg);
    m_cos_crease_max =
        std::cos(std::max(m_p.crease_max, m_p.crease_min + 0.01f) * deg);
    m_color = context.param_color(m_p.color);
    // Boiling re-seeds per block of frames: a function of the frame number
    // only, so any frame renders the same alone or in a sequence.
    uint32_t seed = uint32_t(m_p.seed);
    if (m_p.boil > 0)
        seed += uint32_t(std::max(0, gb.frame_number) / m_p.boil) * 7919u;
    m_noise = PerlinNoise(seed);
    if (m_p.color_mode == InkMode::Darken && !gb.has(Role::Albedo))
        context.warnings->warn(
            gb.source, "outline.color_mode=darken needs the albedo pass, "
                       "which the file lacks; inking with outline.color "
                       "instead");
    m_rebuild = !gb.has(Role::Position);
    if (m_rebuild)
        prepare_rebuild(gb, *context.warnings);
}

/// The depth nearer than which a tenth of the surfaces in the survey's rows
/// lie: the scene's scale, as the frame shows it. 0 when they show none.
static float near_surface_depth(const FrameSurvey& survey)
{
    std::vector<float> depths;
    const Region& dw = survey.header().data_window();
    survey.for_each_row([&](const GBuffer& gb, int y) {
        const BackgroundTest background(gb);
        for (int x = dw.xbegin; x < dw.xend; ++x)
            if (!background(x, y))
                depths.push_back(*gb.at(Role::Depth, x, y));
    });
    return depths.empty() ? 0.0f : percentile(depths, 0.1);
}

void OutlineFrame::resolve_relative_units(const FrameSurvey& survey,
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
    m_p.near = m_p.near_depth * reference;
    m_p.far = m_p.far_depth * reference;
    m_relative_noise = true; // per pixel, from its depth
    // Depth-adaptive thresholds are fractions of each pixel's depth; fixed
    // ones, the same for every pixel, are those of the near depth.
    m_relative_gaps = m_p.depth_adaptive;
    m_p.min_distance = m_p.min_gap * m_p.near;
    m_p.max_distance = m_p.max_gap * m_p.near;
}

void OutlineFrame::prepare_rebuild(const GBuffer& gb,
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

glm::vec2 OutlineFrame::wobble(const SampleTile& tile, int x, int y) const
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

void OutlineFrame::gather(const GBuffer& gb, const Region& area,
                          SampleTile& tile) const
{
    const Region& dw = gb.data_window();
    tile.x0 = area.xbegin;
    tile.y0 = area.ybegin;
    tile.stride = area.width();
    tile.plane = size_t(area.width()) * size_t(area.height());
    // Room for reading the last plane four values at a time.
    tile.values.resize(SampleTile::fields * tile.plane + 3);
    // The data window's column (from its first) each tile column reads.
    tile.columns.resize(size_t(area.width()));
    for (int x = area.xbegin; x < area.xend; ++x)
        tile.columns[size_t(x - area.xbegin)] =
            std::clamp(x, dw.xbegin, dw.xend - 1) - dw.xbegin;
    const bool half_normals = m_has_normal && gb.plane(Role::Normal).half;
    const bool has_alpha = gb.has(Role::Alpha);
    float* v = tile.values.data();
    const size_t n = tile.plane;
    size_t i = 0;
    for (int y = area.ybegin; y < area.yend; ++y) {
        const int sy = std::clamp(y, dw.ybegin, dw.yend - 1);
        const auto row = [&](bool has, Role role) {
            return has ? gb.at(role, dw.xbegin, sy) : nullptr;
        };
        const float* position_row = row(!m_rebuild, Role::Position);
        const float* depth_row = row(m_has_depth, Role::Depth);
        const float* normal_row =
            row(m_has_normal && !half_normals, Role::Normal);
        const Imath::half* half_normal_row =
            half_normals ? gb.half_at(Role::Normal, dw.xbegin, sy) : nullptr;
        const float* object_row = row(m_has_object, Role::ObjectId);
        const float* material_row = row(m_has_material, Role::MaterialId);
        const float* alpha_row = row(has_alpha, Role::Alpha);
        for (int x = area.xbegin; x < area.xend; ++x, ++i) {
            const size_t c = size_t(tile.columns[size_t(x - area.xbegin)]);
            const glm::vec3 p = position_row
                                    ? glm::make_vec3(position_row + 3 * c)
                                    : position(gb, dw.xbegin + int(c), sy);
            glm::vec3 nrm(0.0f);
            if (half_normal_row)
                nrm = {float(half_normal_row[3 * c]),
                       float(half_normal_row[3 * c + 1]),
                       float(half_normal_row[3 * c + 2])};
            else if (normal_row)
                nrm = glm::make_vec3(normal_row + 3 * c);
            const float depth = depth_row ? depth_row[c] : 0.0f;
            const bool background =
                BackgroundTest::of(alpha_row ? alpha_row + c : nullptr,
                                   depth_row ? depth_row + c : nullptr);
            v[SampleTile::Px * n + i] = p.x;
            v[SampleTile::Py * n + i] = p.y;
            v[SampleTile::Pz * n + i] = p.z;
            v[SampleTile::Depth * n + i] = depth;
            v[SampleTile::Nx * n + i] = nrm.x;
            v[SampleTile::Ny * n + i] = nrm.y;
            v[SampleTile::Nz * n + i] = nrm.z;
            v[SampleTile::Object * n + i] = object_row ? object_row[c] : 0.0f;
            v[SampleTile::Material * n + i] =
                material_row ? material_row[c] : 0.0f;
            v[SampleTile::Background * n + i] = background ? 1.0f : 0.0f;
        }
    }
}

OutlineFrame::CentreSetup OutlineFrame::centre_setup(const SampleTile& tile,
                                                     size_t centre) const
{
    const bool near_side = m_p.side == LineSide::Near && m_has_depth;
    const bool c_bg = tile.field(SampleTile::Background)[centre] != 0.0f;
    // On the near side only, the background never carries a line: the
    // silhouette is drawn inside the object.
    if (c_bg && near_side)
        return no_line;
    const float dc = tile.field(SampleTile::Depth)[centre];
    if (m_relative_gaps) {
        // A fraction of the depth at every depth: the ratio is the same in
        // any scene unit. (A background centre only meets silhouettes.)
        const float depth = c_bg ? m_p.near : dc;
        return {false, 0.0f, m_p.min_gap * depth, m_p.max_gap * depth};
    }
    // Depth-adaptive thresholds grow with depth, like the size of a pixel
    // on the surface.
    const float scale = m_p.depth_adaptive && m_has_depth && !c_bg
                            ? std::clamp(dc, m_p.near, m_p.far) / m_p.near
                            : 1.0f;
    return {false, 0.0f, m_p.min_distance * scale, m_p.max_distance * scale};
}

float OutlineFrame::centre_reach(const SampleTile& tile, size_t centre) const
{
    if (!m_p.depth_adaptive)
        return m_p.radius;
    const bool c_bg = tile.field(SampleTile::Background)[centre] != 0.0f;
    const float dc = tile.field(SampleTile::Depth)[centre];
    float width = 1.0f;
    if (m_has_depth && !c_bg) {
        // Width falls off with log depth from 1 at `near` to far_width at
        // `far`, and grows (up to 2x) nearer than `near`.
        if (dc < m_p.near) {
            width = std::min(m_max_width_factor, std::sqrt(m_p.near / dc));
        } else if (m_p.far > m_p.near) {
            float t = std::clamp(std::log(dc / m_p.near) / m_log_depth_range,
                                 0.0f, 1.0f);
            width = std::pow(std::max(m_p.far_width, 1e-3f), t);
        }
    }
    return std::max(m_p.radius * width, std::min(m_p.min_radius, m_p.radius));
}

namespace {

using OIIO::simd::vbool4;
using OIIO::simd::vfloat4;

// std::max, std::clamp and the GLSL smoothstep lane by lane, with the same
// comparisons, so a NaN propagates (or not) exactly as in scalar code.
// SSE's max(x, y) is x > y ? x : y and min(x, y) is x < y ? x : y: with the
// operands in this order they are std::max and std::clamp in one
// instruction each, where a select costs three.
vfloat4 max4(const vfloat4& a, const vfloat4& b)
{
#if OIIO_SIMD_SSE
    return OIIO::simd::max(b, a);
#else
    return OIIO::simd::select(a < b, b, a);
#endif
}

vfloat4 clamp4(const vfloat4& v, const vfloat4& lo, const vfloat4& hi)
{
#if OIIO_SIMD_SSE
    return OIIO::simd::min(hi, OIIO::simd::max(lo, v));
#else
    return OIIO::simd::select(v < lo, lo, OIIO::simd::select(hi < v, hi, v));
#endif
}

/// smoothstep(edge0, edge0 + span, x), with span = edge1 - edge0 computed
/// once by the caller (the same value, so the same result).
vfloat4 smoothstep4(const vfloat4& edge0, const vfloat4& span, const vfloat4& x)
{
    const vfloat4 t =
        clamp4((x - edge0) / span, vfloat4::Zero(), vfloat4::One());
    return t * t * (vfloat4(3.0f) - vfloat4(2.0f) * t);
}

/// out[i] = op(in[i], ..., in[i + k - 1]) for i in [0, n - k], where each
/// element is `width` floats, reduced lane by lane: van Herk and
/// Gil-Werman's running extremes within blocks of k, so three operations
/// an element whatever the window's size.
template <class Op>
void window_reduce(const float* in, size_t n, size_t k, size_t width,
                   float* out, std::vector<float>& prefix,
                   std::vector<float>& suffix, Op op)
{
    prefix.resize(n * width);
    suffix.resize(n * width);
    for (size_t b = 0; b < n; b += k) {
        const size_t e = std::min(n, b + k);
        std::copy_n(in + b * width, width, prefix.data() + b * width);
        for (size_t i = b + 1; i < e; ++i) {
            const float* a = in + i * width;
            float* g = prefix.data() + i * width;
            const float* before = g - width;
            for (size_t w = 0; w < width; ++w)
                g[w] = op(before[w], a[w]);
        }
        std::copy_n(in + (e - 1) * width, width,
                    suffix.data() + (e - 1) * width);
        for (size_t i = e - 1; i-- > b;) {
            const float* a = in + i * width;
            float* h = suffix.data() + i * width;
            const float* after = h + width;
            for (size_t w = 0; w < width; ++w)
                h[w] = op(after[w], a[w]);
        }
    }
    for (size_t i = 0; i + k <= n; ++i) {
        const float* h = suffix.data() + i * width;
        const float* g = prefix.data() + (i + k - 1) * width;
        float* o = out + i * width;
        for (size_t w = 0; w < width; ++w)
            o[w] = op(h[w], g[w]);
    }
}

} // namespace

void OutlineFrame::quiet_limits(const SampleTile& tile, int reach, int y0,
                                int y1, int groups,
                                OutlineScratch& scratch) const
{
    using F = SampleTile::Field;
    const size_t plane = tile.plane, stride = size_t(tile.stride),
                 tile_rows = plane / stride, rows = size_t(y1 - y0);
    const float *px = tile.field(F::Px), *py = tile.field(F::Py),
                *pz = tile.field(F::Pz), *nx = tile.field(F::Nx),
                *ny = tile.field(F::Ny), *nz = tile.field(F::Nz),
                *object = tile.field(F::Object),
                *material = tile.field(F::Material),
                *background = tile.field(F::Background);
    // Positions from the tile's middle, so the plane offsets below stay
    // near the size of the tile rather than of the scene.
    const size_t middle = tile_rows / 2 * stride + stride / 2;
    glm::vec3 origin(px[middle], py[middle], pz[middle]);
    if (!std::isfinite(origin.x + origin.y + origin.z))
        origin = glm::vec3(0.0f);
    // Per pixel: the offset of its tangent plane, s = (P - origin) . n,
    // |n|^2, and whether it, or its pair with the next pixel across or
    // down, could ink whatever the distances (a background pixel, an ID
    // boundary, a value that is not finite: v - v is 0 only for a finite
    // v). Four pixels at a time, over whole planes rounded up to fours
    // (the tile's planes have room after the last).
    const size_t padded = (plane + 3) / 4 * 4;
    scratch.derived.resize(3 * padded);
    float* offset = scratch.derived.data();
    float* length2 = offset + padded;
    float* inks = length2 + padded;
    const vfloat4 ox(origin.x), oy(origin.y), oz(origin.z);
    for (size_t i = 0; i < padded; i += 4) {
        const vfloat4 x(px + i), y(py + i), z(pz + i), a(nx + i), b(ny + i),
            c(nz + i);
        ((x - ox) * a + (y - oy) * b + (z - oz) * c).store(offset + i);
        (a * a + b * b + c * c).store(length2 + i);
        const vfloat4 sum =
            x + y + z + a + b + c + vfloat4(object + i) + vfloat4(material + i);
        OIIO::simd::select((vfloat4(background + i) != vfloat4::Zero()) |
                               !(sum - sum == vfloat4::Zero()),
                           vfloat4::One(), vfloat4::Zero())
            .store(inks + i);
    }
    const auto differ = [&](size_t i, size_t j) {
        return ((object[i] != object[j]) | (material[i] != material[j])) ? 1.0f
                                                                         : 0.0f;
    };
    for (size_t r = 0; r < tile_rows; ++r)
        for (size_t i = r * stride; i + 1 < (r + 1) * stride; ++i)
            inks[i] = std::max(inks[i], differ(i, i + 1));
    for (size_t i = 0; i + stride < plane; ++i)
        inks[i] = std::max(inks[i], differ(i, i + stride));
    // Each field's least and greatest value over every centre group's
    // window: over each four columns of the tile, then the window's rows
    // (2 reach + 1), then its columns (the 2 reach + 4 of four centres'
    // taps, rounded out to whole fours: the tile's first column is the
    // first group's first).
    enum Stat {
        PxLo,
        PxHi,
        PyLo,
        PyHi,
        PzLo,
        PzHi,
        NxLo,
        NxHi,
        NyLo,
        NyHi,
        NzLo,
        NzHi,
        OffsetLo,
        OffsetHi,
        Length2Lo,
        Length2Hi, // unused
        InksLo,    // unused
        InksHi,
        stats
    };
    const size_t tile_groups = (stride + 3) / 4,
                 across = (size_t(2 * reach + 4) + 3) / 4,
                 tall = size_t(2 * reach + 1);
    scratch.column.resize(2 * tile_rows * tile_groups);
    scratch.window.resize(2 * rows * tile_groups);
    // Each stat's values for the rows' groups, in fours.
    const size_t in_fours = (rows * size_t(groups) + 3) / 4 * 4;
    // (The last four's unused lanes hold whatever they held: never read.)
    scratch.extremes.resize(stats * in_fours);
    const auto lo = [](float a, float b) { return std::min(a, b); };
    const auto hi = [](float a, float b) { return std::max(a, b); };
    const float* inputs[] = {px, py, pz, nx, ny, nz, offset, length2, inks};
    for (int f = 0; f < stats / 2; ++f) {
        const float* in = inputs[f];
        float* column_lo = scratch.column.data();
        float* column_hi = column_lo + tile_rows * tile_groups;
        for (size_t r = 0; r < tile_rows; ++r) {
            const float* row = in + r * stride;
            float* out_lo = column_lo + r * tile_groups;
            float* out_hi = column_hi + r * tile_groups;
            size_t g = 0;
            for (; 4 * g + 16 <= stride; g += 4) { // four groups at once
                vfloat4 a(row + 4 * g), b(row + 4 * g + 4), c(row + 4 * g + 8),
                    d(row + 4 * g + 12);
                OIIO::simd::transpose(a, b, c, d);
                OIIO::simd::min(OIIO::simd::min(a, b), OIIO::simd::min(c, d))
                    .store(out_lo + g);
                OIIO::simd::max(OIIO::simd::max(a, b), OIIO::simd::max(c, d))
                    .store(out_hi + g);
            }
            for (; g < tile_groups; ++g) {
                out_lo[g] = out_hi[g] = row[4 * g];
                for (size_t x = 4 * g + 1; x < std::min(stride, 4 * g + 4);
                     ++x) {
                    out_lo[g] = std::min(out_lo[g], row[x]);
                    out_hi[g] = std::max(out_hi[g], row[x]);
                }
            }
        }
        float* window_lo = scratch.window.data();
        float* window_hi = window_lo + rows * tile_groups;
        window_reduce(column_lo, tile_rows, tall, tile_groups, window_lo,
                      scratch.prefix, scratch.suffix, lo);
        window_reduce(column_hi, tile_rows, tall, tile_groups, window_hi,
                      scratch.prefix, scratch.suffix, hi);
        for (int side = 0; side < 2; ++side) {
            const float* window = side ? window_hi : window_lo;
            float* stat =
                scratch.extremes.data() + size_t(2 * f + side) * in_fours;
            for (size_t r = 0; r < rows; ++r) {
                const float* w = window + r * tile_groups;
                float* out = stat + r * size_t(groups);
                std::copy_n(w, groups, out);
                for (size_t j = 1; j < across; ++j)
                    for (size_t g = 0; g < size_t(groups); ++g)
                        out[g] = side ? std::max(out[g], w[g + j])
                                      : std::min(out[g], w[g + j]);
            }
        }
    }
    const bool plane_metric = m_p.metric == EdgeMetric::Plane && m_has_normal;
    const bool creases = m_has_normal && m_p.normal_weight > 0;
    scratch.quiet.resize(in_fours);
    using OIIO::simd::abs;
    using OIIO::simd::max;
    using OIIO::simd::min;
    using OIIO::simd::sqrt;
    const vfloat4 one = vfloat4::One();
    const auto norm = [](const vfloat4& x, const vfloat4& y, const vfloat4& z) {
        return sqrt(x * x + y * y + z * z);
    };
    for (size_t i = 0; i < in_fours; i += 4) { // four groups at a time
        const auto v = [&](Stat k) {
            return vfloat4(scratch.extremes.data() + size_t(k) * in_fours + i);
        };
        const auto far_from = [&](Stat low, float from) {
            return max(abs(v(low) - vfloat4(from)),
                       abs(v(Stat(low + 1)) - vfloat4(from)));
        };
        const vfloat4 position_range =
            norm(v(PxHi) - v(PxLo), v(PyHi) - v(PyLo), v(PzHi) - v(PzLo));
        const vfloat4 normal_range =
            norm(v(NxHi) - v(NxLo), v(NyHi) - v(NyLo), v(NzHi) - v(NzLo));
        const vfloat4 reach_from_origin =
            norm(far_from(PxLo, origin.x), far_from(PyLo, origin.y),
                 far_from(PzLo, origin.z));
        const vfloat4 longest_normal = norm(
            far_from(NxLo, 0.0f), far_from(NyLo, 0.0f), far_from(NzLo, 0.0f));
        // Crease lines start where n_c . n_q falls to cos(crease_min); it
        // is at least |n|^2 - |n_c - n_q|^2 / 2 for the shortest normal.
        vbool4 quiet = v(InksHi) == vfloat4::Zero();
        if (creases)
            quiet &=
                v(Length2Lo) - vfloat4(0.5f) * normal_range * normal_range >
                vfloat4(m_cos_crease_min) +
                    vfloat4(1e-3f) * max(one, longest_normal * longest_normal);
        // A tap's difference is at most |P_q - P_c| (times |n| off the
        // tangent planes); off the planes it is also at most the spread of
        // the plane offsets plus |P - origin| |n_c - n_q|, small on flat
        // ground however wide the window spans it.
        vfloat4 bound = position_range;
        if (plane_metric)
            bound = min(position_range * longest_normal,
                        v(OffsetHi) - v(OffsetLo) +
                            reach_from_origin * normal_range);
        // Room for the rounding of the kernel's sums and of these.
        const vfloat4 limit =
            bound * vfloat4(1.001f) + vfloat4(1e-5f) *
                                          (position_range + reach_from_origin) *
                                          max(one, longest_normal);
        // A NaN limit compares false with every lo: no skip.
        OIIO::simd::select(quiet, limit,
                           vfloat4(std::numeric_limits<float>::infinity()))
            .store(scratch.quiet.data() + i);
    }
}

vfloat4 OutlineFrame::pixel_alpha4(const GBuffer& gb, const SampleTile& tile,
                                   const std::vector<int>& tap_offsets, int x,
                                   int y, int lanes, float quiet_below) const
{
    size_t centre[4];
    if (m_p.distortion <= 0) {
        for (int l = 0; l < 4; ++l)
            centre[l] = tile.index(x + l, y);
        return line_alpha4(tile, tap_offsets, centre, true, lanes, quiet_below);
    }
    const Region& dw = gb.data_window();
    int ix[4], iy[4];
    float fx[4], fy[4];
    for (int l = 0; l < 4; ++l) {
        // The whole and fractional offsets of the offset alone, so they are
        // the same wherever the surface is in the frame.
        const glm::vec2 d =
            l < lanes ? wobble(tile, x + l, y) : glm::vec2(0.0f);
        const glm::vec2 whole = glm::floor(d);
        ix[l] = x + l + int(whole.x);
        iy[l] = y + int(whole.y);
        fx[l] = d.x - whole.x;
        fy[l] = d.y - whole.y;
    }
    // The corners in a fixed order, each clamped to the data window.
    vfloat4 alpha = vfloat4::Zero();
    for (int corner = 0; corner < 4; ++corner) {
        const int cx = corner & 1, cy = corner >> 1;
        float weight[4];
        for (int l = 0; l < 4; ++l) {
            weight[l] =
                (cx ? fx[l] : 1.0f - fx[l]) * (cy ? fy[l] : 1.0f - fy[l]);
            centre[l] =
                tile.index(std::clamp(ix[l] + cx, dw.xbegin, dw.xend - 1),
                           std::clamp(iy[l] + cy, dw.ybegin, dw.yend - 1));
        }
        if (weight[0] == 0 && weight[1] == 0 && weight[2] == 0 &&
            weight[3] == 0)
            continue; // a whole-pixel offset: this corner adds nothing
        alpha += vfloat4(weight) *
                 line_alpha4(tile, tap_offsets, centre, false, lanes,
                             std::numeric_limits<float>::infinity());
    }
    return alpha;
}

vfloat4 OutlineFrame::line_alpha4(const SampleTile& tile,
                                  const std::vector<int>& tap_offsets,
                                  const size_t centre[4], bool contiguous,
                                  int lanes, float quiet_below) const
{
    using F = SampleTile::Field;
    float lane_reach[4], lane_lo[4], lane_hi[4];
    bool any_line = false;
    vbool4 active = vbool4::False();
    for (int l = 0; l < 4; ++l) {
        const CentreSetup setup =
            l < lanes ? centre_setup(tile, centre[l]) : no_line;
        lane_reach[l] = setup.reach;
        lane_lo[l] = setup.lo;
        lane_hi[l] = setup.hi;
        active.setcomp(l, !setup.empty);
        any_line |= !setup.empty;
    }
    if (!any_line)
        return vfloat4::Zero();
    // Every tap's difference below where each line starts, and nothing
    // else to ink: each tap's edge is +0, and so is the alpha.
    bool quiet = true;
    for (int l = 0; l < lanes; ++l)
        quiet &= !active[l] || quiet_below < lane_lo[l];
    if (quiet)
        return vfloat4::Zero();
    for (int l = 0; l < lanes; ++l)
        if (active[l])
            lane_reach[l] = centre_reach(tile, centre[l]);
    const vbool4 has_line = active;
    // One load a field for four side-by-side pixels, else one per lane.
    auto load = [&](F f, int offset) {
        const float* plane = tile.field(f);
        auto at = [&](int lane) {
            return plane + (ptrdiff_t(centre[lane]) + offset);
        };
        if (contiguous)
            return vfloat4(at(0));
        return vfloat4(*at(0), *at(1), *at(2), *at(3));
    };
    const vfloat4 reach(lane_reach), lo(lane_lo), hi(lane_hi);
    const vfloat4 zero = vfloat4::Zero(), one = vfloat4::One();
    const vfloat4 fringe(line_fringe(m_p.antialias));
    const bool near_side = m_p.side == LineSide::Near && m_has_depth;
    const bool plane_metric = m_p.metric == EdgeMetric::Plane && m_has_normal;
    const bool creases = m_has_normal && m_p.normal_weight > 0;
    const vfloat4 pcx = load(F::Px, 0), pcy = load(F::Py, 0),
                  pcz = load(F::Pz, 0);
    const vfloat4 dc = load(F::Depth, 0);
    const vfloat4 ncx = load(F::Nx, 0), ncy = load(F::Ny, 0),
                  ncz = load(F::Nz, 0);
    const vfloat4 oc = load(F::Object, 0), mc = load(F::Material, 0);
    const vbool4 c_bg = load(F::Background, 0) != zero;
    const vfloat4 object_weight(m_p.object_weight),
        material_weight(m_p.material_weight);
    const vfloat4 crease_min(m_cos_crease_min),
        crease_span(m_cos_crease_max - m_cos_crease_min);
    const vfloat4 normal_weight(m_p.normal_weight);
    const vfloat4 span = hi - lo;
    // The weights' tap-independent parts, summed in the scalar order:
    // (reach + fringe) - distance, (0.5 reach + 1) - distance.
    const vfloat4 line_reach = reach + fringe;
    const vfloat4 crease_reach = m_p.antialias
                                     ? vfloat4(0.5f) * reach + one
                                     : vfloat4(0.5f) * reach + vfloat4(0.5f);

    vfloat4 best = zero;
    for (size_t t = 0; t < m_taps.size(); ++t) {
        const vfloat4 distance(m_taps[t].distance);
        // Taps are sorted by distance, so a pixel's weight only falls from
        // here: a lane is done once it cannot gain.
        const vfloat4 w =
            m_p.antialias
                ? clamp4(line_reach - distance, zero, one)
                : OIIO::simd::select(distance <= line_reach, one, zero);
        active &= !(w <= best);
        if (OIIO::simd::none(active))
            break;
        const int offset = tap_offsets[t];
        const vbool4 q_bg = load(F::Background, offset) != zero;
        // Silhouette against the background; nothing between two
        // background pixels.
        const vbool4 silhouette = c_bg | q_bg;
        vfloat4 edge = OIIO::simd::select(c_bg & q_bg, zero, one);
        vfloat4 lane_best = best;
        if (OIIO::simd::any(active & (!silhouette))) {
            const vfloat4 dq = load(F::Depth, offset);
            // A neighbour in front belongs to the other side of the edge.
            const vbool4 behind = near_side ? dq >= dc : vbool4::True();
            const vfloat4 dx = load(F::Px, offset) - pcx,
                          dy = load(F::Py, offset) - pcy,
                          dz = load(F::Pz, offset) - pcz;
            const vfloat4 nqx = load(F::Nx, offset), nqy = load(F::Ny, offset),
                          nqz = load(F::Nz, offset);
            vfloat4 d;
            if (plane_metric)
                d = max4(OIIO::simd::abs(dx * ncx + dy * ncy + dz * ncz),
                         OIIO::simd::abs(dx * nqx + dy * nqy + dz * nqz));
            else
                d = OIIO::simd::sqrt(dx * dx + dy * dy + dz * dz);
            vfloat4 surface_edge = smoothstep4(lo, span, d);
            if (m_has_object)
                surface_edge = OIIO::simd::select(
                    load(F::Object, offset) != oc,
                    max4(surface_edge, object_weight), surface_edge);
            if (m_has_material)
                surface_edge = OIIO::simd::select(
                    load(F::Material, offset) != mc,
                    max4(surface_edge, material_weight), surface_edge);
            edge = OIIO::simd::select(
                silhouette, edge,
                OIIO::simd::select(behind, surface_edge, zero));
            // A crease joins two faces of one surface, so it has no near
            // side: both sides draw, each with half the width, and the line
            // is centred on it. A neighbour across a depth edge in front is
            // another surface, not a crease.
            if (creases) {
                const vfloat4 crease =
                    smoothstep4(crease_min, crease_span,
                                ncx * nqx + ncy * nqy + ncz * nqz) *
                    normal_weight;
                const vfloat4 wc =
                    m_p.antialias ? clamp4(crease_reach - distance, zero, one)
                                  : OIIO::simd::select(distance <= crease_reach,
                                                       one, zero);
                // Only active lanes: a crease's weight can exceed the
                // line weight that retired a lane (at reach < 1).
                const vbool4 draws =
                    active & (!silhouette) & (behind | (d < lo));
                lane_best =
                    OIIO::simd::select(draws, max4(best, crease * wc), best);
            }
        }
        // A retired lane's w * edge is at most w, so at most its best: no
        // select needed (lanes without a line are zeroed at the end).
        best = max4(lane_best, w * edge);
    }
    return OIIO::simd::select(has_line, best * vfloat4(m_p.opacity), zero);
}

void OutlineFrame::run(const GBuffer& gb, const PaintTarget& target,
                       const Region& roi, Scratch& scratch) const
{
    // Line alpha over the region plus a 1 px ring, so despeckling can see
    // every neighbour without depending on how the frame was split.
    const Region& dw = gb.data_window();
    const int ring = m_p.despeckle ? 1 : 0;
    const int x0 = std::max(dw.xbegin, roi.xbegin - ring),
              x1 = std::min(dw.xend, roi.xend + ring);
    const int y0 = std::max(dw.ybegin, roi.ybegin - ring),
              y1 = std::min(dw.yend, roi.yend + ring);
    const int w = x1 - x0;
    // The scheduler's, kept from region to region: a fresh buffer per
    // region is a large allocation (mmap and munmap, with page faults and
    // TLB shootdowns every time).
    OutlineScratch& buffers = scratch.get<OutlineScratch>();
    std::vector<float>& alpha = buffers.alpha;
    alpha.resize(size_t(w) * size_t(y1 - y0));
    // Columns of tiles whose samples (with the taps' reach around them)
    // stay in the core's cache; pixels four at a time.
    constexpr int tile_columns = 256;
    const int margin = tap_reach(m_taps) + wobble_reach(m_p);
    const int stride = (std::min(tile_columns, w) + 3) / 4 * 4 + 2 * margin;
    std::vector<int>& tap_offsets = buffers.tap_offsets;
    tap_offsets.resize(m_taps.size());
    for (size_t t = 0; t < m_taps.size(); ++t)
        tap_offsets[t] = m_taps[t].dy * stride + m_taps[t].dx;
    SampleTile& tile = buffers.tile;
    // Quiet windows are found around undistorted centres.
    const bool find_quiet = m_p.distortion <= 0;
    for (int tx0 = x0; tx0 < x1; tx0 += tile_columns) {
        const int tx1 = std::min(x1, tx0 + tile_columns);
        gather(gb,
               Region(tx0 - margin, tx0 - margin + stride, y0 - margin,
                      y1 + margin),
               tile);
        const int groups = (tx1 - tx0 + 3) / 4;
        if (find_quiet)
            quiet_limits(tile, margin, y0, y1, groups, buffers);
        for (int y = y0; y < y1; ++y)
            for (int x = tx0; x < tx1; x += 4) {
                const int lanes = std::min(4, tx1 - x);
                const float quiet_below =
                    find_quiet ? buffers.quiet[size_t(y - y0) * size_t(groups) +
                                               size_t((x - tx0) / 4)]
                               : std::numeric_limits<float>::infinity();
                const vfloat4 a = pixel_alpha4(gb, tile, tap_offsets, x, y,
                                               lanes, quiet_below);
                for (int l = 0; l < lanes; ++l)
                    alpha[size_t(y - y0) * size_t(w) + size_t(x + l - x0)] =
                        a[l];
            }
    }
    auto at = [&](int x, int y) {
        return alpha[size_t(y - y0) * size_t(w) + size_t(x - x0)];
    };

    const bool darken =
        m_p.color_mode == InkMode::Darken && gb.has(Role::Albedo);
    target.paint_with([&](const auto& painter) {
        for (int y = roi.ybegin; y < roi.yend; ++y)
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                float a = at(x, y);
                // Most pixels have no line, and the scheduler has cleared
                // the region's mask to +0 already.
                if (a == 0.0f && !std::signbit(a))
                    continue;
                if (a > 0.0f && m_p.despeckle) {
                    float neighbour = 0.0f;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx)
                            if ((dx || dy) && x + dx >= x0 && x + dx < x1 &&
                                y + dy >= y0 && y + dy < y1)
                                neighbour =
                                    std::max(neighbour, at(x + dx, y + dy));
                    if (neighbour < 0.1f)
                        a = 0.0f;
                }
                if (a <= 0.0f) {
                    painter.set_mask(x, y, a);
                    continue;
                }
                glm::vec3 ink = m_color;
                if (darken)
                    ink = gb.vec3(Role::Albedo, x, y) * m_p.darken;
                painter.paint(x, y, ink, a);
            }
    });
}

class OutlinePass final : public Pass {
public:
    explicit OutlinePass(const OutlineParams& params) : m_p(params)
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
        if (m_p.color_mode == InkMode::Darken)
            d.use_if_present({Role::Albedo}, Storage::Half);
        // The taps around the (distorted) centre, plus the despeckle ring.
        d.halo_rows = tap_reach(outline_taps(m_p, has(Role::Depth))) +
                      wobble_reach(m_p) + (m_p.despeckle ? 1 : 0);
        d.blend = Blend::Over;
        return d;
    }

    std::unique_ptr<PassState>
    prepare(const FrameSurvey& survey,
            const PrepareContext& context) const override
    {
        auto frame = std::make_unique<OutlineFrame>(m_p);
        frame->prepare(survey, context);
        return frame;
    }

    void run(const RunContext& context, const PaintTarget& target,
             const Region& roi) const override
    {
        state_as<OutlineFrame>(context.state)
            .run(context.gbuffer, target, roi, context.scratch);
    }

private:
    OutlineParams m_p;
};

} // namespace

PassInfo outline_pass_info()
{
    return {"outline",
            "ink lines at position, normal-crease and ID edges (paper II)",
            &outline_table().defs(), [](const ParamSet& set) {
                return std::make_unique<OutlinePass>(
                    outline_table().resolve(set));
            }};
}

} // namespace comicpass
