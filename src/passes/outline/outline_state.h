// comicpass: the outline pass's frame state (internal to passes/outline/):
// its parameters, what prepare() resolves for a frame, and the pieces of
// the line kernel, each in a file of its own: frame_setup.cpp (prepare,
// relative units, positions from depth), wobble.cpp (the noise),
// tile_gather.cpp (a tile's inputs and each centre's thresholds),
// quiet_windows.cpp (groups of centres that provably ink nothing),
// line_kernel.cpp (the line alpha, four pixels at a time, and run()).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <vector>

#include <OpenImageIO/simd.h>
#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "passes/common/lighting.h"
#include "passes/common/noise.h"
#include "passes/common/pass_util.h"
#include "passes/common/taps.h"
#include "passes/pass.h"
#include "util/pixel_memory.h"

namespace comicpass::outline {

enum class EdgeMetric { Distance, Plane };
enum class LineSide { Near, Both };
enum class InkMode { Static, Darken };
enum class LineStyle { Field, Strokes };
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
    float normal_weight, min_crease, max_crease;
    float object_weight, material_weight;
    glm::vec3 ink_color;
    InkMode ink_mode;
    /// Strokes: the lines are painted by the pipeline as brushed strokes
    /// chained from the pass's edges (pipeline/brushed_strokes), not here.
    LineStyle style;
    float darken;
    float opacity;
    float distortion, distortion_scale, distortion_frequency,
        distortion_relative_frequency;
    NoiseSpace distortion_space;
    int seed, boil;
    float fov;
    float light_weight;
    float contour_weight;
};

/// Inner occluding contours: where the surface turns away from the viewer
/// (n . v falls towards 0) over a depth step too small for the position
/// edge, such as an ear's rim over its bowl or a cheek over the jaw. A
/// neighbour behind the centre whose n . v exceeds the centre's by
/// contour_jump_lo is on another sheet of the surface, fully at
/// contour_jump_hi; the position step must be at least contour_gap_lo of
/// the line's start (fully at contour_gap_hi), so that bumps in the
/// normals alone never draw.
constexpr float contour_jump_lo = 0.1f, contour_jump_hi = 0.25f,
                contour_gap_lo = 0.35f, contour_gap_hi = 0.8f;

/// Line weight from the light at full outline.light_weight: this many
/// times the width in full shadow, and line_weight_lit where the diffuse
/// light is white, as an inker draws the side away from the light heavier.
constexpr float line_weight_dark = 1.5f, line_weight_lit = 0.6f;

/// The width factor for diffuse intensity `intensity` (1 = white) at
/// outline.light_weight `amount`: 1 at amount 0.
inline float light_width_factor(float intensity, float amount)
{
    const float t = smoothstep(0.0f, 1.0f, intensity);
    const float full =
        line_weight_dark + (line_weight_lit - line_weight_dark) * t;
    return 1.0f + amount * (full - 1.0f);
}

/// The parameter table of outline.*.
const ParamTable<OutlineParams>& outline_table();

/// How far past the line's reach a neighbour still inks a pixel. A
/// neighbour at centre distance d across an edge puts the edge d - 1/2
/// from the pixel's centre, and a line `reach` wide on the pixel's side
/// covers min(1, reach + 1 - d) of it (antialiased), or all of it when its
/// centre is within reach (d <= reach + 1/2): so a line of any width, a
/// sub-pixel one too, inks `reach` pixels across, and a frame at half the
/// resolution has half the width where the full one had its all.
inline float line_fringe(bool antialias) { return antialias ? 1.0f : 0.5f; }

/// The taps of the outline kernel: wide enough for depth-adaptive lines,
/// which are up to twice as wide on near objects.
inline std::vector<Tap> outline_taps(const OutlineParams& p, bool has_depth)
{
    float width_factor = (p.depth_adaptive && has_depth) ? 2.0f : 1.0f;
    if (p.light_weight > 0.0f)
        width_factor *= light_width_factor(0.0f, p.light_weight);
    return make_taps(p.kernel, p.radius * width_factor,
                     line_fringe(p.antialias));
}

/// How far (whole pixels, x or y) the wobble moves a centre, with the
/// pixel after it that the bilinear lookup reads.
inline int wobble_reach(const OutlineParams& p)
{
    return p.distortion > 0 ? int(std::ceil(p.distortion)) + 1 : 0;
}

/// The farthest a tap reaches from its centre, in x or y.
inline int tap_reach(const std::vector<Tap>& taps)
{
    int reach = 0;
    for (const Tap& tap : taps)
        reach = std::max({reach, std::abs(tap.dx), std::abs(tap.dy)});
    return reach;
}

/// The outline of one frame: the parameters with everything prepare()

/// resolved from the frame's header and survey.
class OutlineState final : public PassState {
public:
    OutlineState(const OutlineParams& params, const LightParams& light)
        : m_p(params), m_light(light)
    {
    }

    void prepare(const GBufferSurvey& survey, const PrepareContext& context);
    void run(const GBuffer& gb, const PaintTarget& target, const Region& roi,
             Scratch& scratch) const;

    // The kernel's working types (the quiet-window helpers take them).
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
            Facing, ///< n . v: 1 facing the camera, 0 edge-on
            fields
        };
        ScratchVector<float> values;     ///< `fields` planes of stride * rows
        std::vector<int> columns;        ///< gather()'s
        const GBuffer* source = nullptr; ///< what was gathered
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
        /// Field f of four centres (tile indices) `offset` apart from each:
        /// one load where they are side by side (`contiguous`).
        OIIO::simd::vfloat4 four(Field f, const size_t centre[4],
                                 bool contiguous, ptrdiff_t offset = 0) const
        {
            const float* p = field(f);
            const auto at = [&](int lane) {
                return p + (ptrdiff_t(centre[lane]) + offset);
            };
            if (contiguous)
                return OIIO::simd::vfloat4(at(0));
            return OIIO::simd::vfloat4(*at(0), *at(1), *at(2), *at(3));
        }
    };
    /// The edge between two neighbouring pixels, as one of them sees it.
    struct PairEdge {
        float strength;
        EdgeKind kind;
    };
    /// Each pixel's line thresholds (CentreSetups), for the edges.
    struct EdgeScratch {
        ScratchVector<float> lo, hi;
        ScratchVector<unsigned char> empty;
    };
    /// A region's buffers, the scheduler's (Scratch::get): they stay
    /// allocated from region to region.
    struct OutlineScratch {
        EdgeScratch edges;
        ScratchVector<float> alpha;
        std::vector<int> tap_offsets;
        SampleTile tile;
        /// quiet_limits(): per group of four centres, per row, over the
        /// widest window the taps reach, and over the window of lines
        /// that are not wide (m_short_reach).
        ScratchVector<float> quiet, quiet_short;
        /// The fields' extremes over the same windows (window_stats()),
        /// `stat_stride` floats a field, and the positions' origin they
        /// were taken from.
        ScratchVector<float> extremes, extremes_short;
        size_t stat_stride = 0;
        glm::vec3 origin{0.0f};
        ScratchVector<float> derived, column, window, prefix, suffix;
    };

private:
    /// Where the lines' thresholds stand at four centre pixels (tile
    /// indices; side by side when `contiguous`, else as given); lanes from
    /// `lanes` on are empty.
    struct CentreSetups {
        OIIO::simd::vbool4 empty; ///< no line at all (background, near side)
        /// Nearer than the near depth: the line may be wider there, its
        /// taps beyond m_short_reach.
        OIIO::simd::vbool4 wide;
        OIIO::simd::vfloat4 lo, hi; ///< 0 where empty
    };
    CentreSetups centre_setups(const SampleTile& tile, const size_t centre[4],
                               bool contiguous, int lanes) const;
    /// Whether a centre of the tile's rows [y0, y1) and columns [x0, x1)
    /// has a wide line (CentreSetups::wide).
    bool has_wide_lines(const SampleTile& tile, int x0, int x1, int y0,
                        int y1) const;
    void gather(const GBuffer& gb, const Region& area, SampleTile& tile) const;
    /// The edges between each pixel of `roi` and its neighbours to the
    /// right and below (edge_crossings.cpp), into `edges`' rows.
    void record_crossings(const GBuffer& gb, const Region& roi,
                          OutlineScratch& buffers, LineEdges& edges) const;
    void gather_thresholds(const SampleTile& tile, EdgeScratch& scratch) const;
    /// The edge that centre `c` draws towards its neighbour `q` (tile
    /// indices): the kernel's terms for the one tap, with a crease at least
    /// `wide_crease` (gradual_crease()).
    PairEdge edge_towards(const SampleTile& tile, const EdgeScratch& scratch,
                          size_t c, size_t q, float wide_crease) const;
    /// The crease between neighbours `a` and `b` (b after a on its axis)
    /// over the pixel beyond each, where their normals turn most.
    float gradual_crease(const SampleTile& tile, size_t a, size_t b) const;
    /// Whether neighbours `a` and `b`, on an edge of `kind`, are two
    /// objects touching: other IDs, less apart in depth than the step that
    /// draws a full position line (so which is in front is not sure).
    bool touching(const SampleTile& tile, const EdgeScratch& scratch, size_t a,
                  size_t b, EdgeKind kind) const;
    /// The angle (radians) between the normals of `front` and of `inner`,
    /// its neighbour away from the edge.
    float turn_rate(const SampleTile& tile, size_t front, size_t inner) const;
    void tile_crossings(const SampleTile& tile, const EdgeScratch& scratch,
                        int x0, int x1, int y0, int y1, LineEdges& edges) const;
    float centre_reach(const SampleTile& tile, size_t centre) const;
    /// The line width factor from the light at a centre: read where a
    /// centre's reach is, not gathered for every pixel a tap may read.
    float light_weight(const SampleTile& tile, size_t centre) const;
    /// The tile's n . v plane from its positions and normals (of any
    /// length: the view from the eye and the normal are normalised), four
    /// pixels at a time.
    void gather_facing(SampleTile& tile) const;
    /// For each group of four side-by-side centres (x = the tile's first
    /// centre column + 4 g, rows [y0, y1)) whose taps reach at most
    /// m_short_reach pixels on each axis, and (when some centre has a
    /// `wide` line, or no line is short) for those whose taps reach less
    /// than `margin` (the tile's margin): a distance below
    /// which every tap's position difference is sure to lie, when no tap
    /// can meet anything else that inks (background, another ID, a crease,
    /// a non-finite value); +inf when one might. A group whose centres'
    /// line starts beyond it, and that can draw no inner contour (no tap
    /// faces the camera more than its centre by contour_jump_lo, or no
    /// step reaches contour_gap_lo of the line's start), gets no line,
    /// without a tap being read.
    void quiet_limits(const SampleTile& tile, int margin, int y0, int y1,
                      int groups, bool wide, OutlineScratch& scratch) const;
    /// quiet_limits()'s steps: the extremes of each field over every
    /// group's window of `reach` (`inset` pixels inside the tile's
    /// margin), then the bounds they prove.
    void window_stats(const SampleTile& tile, int reach, int inset, size_t rows,
                      int groups, const float* const* inputs, size_t in_fours,
                      OutlineScratch& scratch,
                      ScratchVector<float>& extremes) const;
    void quiet_bounds(const glm::vec3& origin, size_t in_fours,
                      const ScratchVector<float>& extremes,
                      ScratchVector<float>& quiet_below) const;
    /// One window of quiet_limits() for four centres: its bound (+inf for
    /// none), and its fields' extremes (`stride` floats apart; null when
    /// it was not computed).
    struct QuietWindow {
        float below = std::numeric_limits<float>::infinity();
        const float* stats = nullptr;
        size_t stride = 0;
    };
    /// Those of the window for lines of any width, and of the window for
    /// lines that are not wide, and the origin of their positions.
    struct QuietBelow {
        QuietWindow any_width, not_wide;
        glm::vec3 origin{0.0f};
    };
    /// Which of four centres (a group) provably ink nothing: the empty
    /// ones, those below their window's bound (when no inner contour can
    /// be drawn either), and, where the group's bound does not hold, those
    /// whose own distance to the window's extremes proves it: a centre in
    /// the middle of a curved window is much nearer every tap than the
    /// window is wide, and its normal meets theirs at a smaller angle.
    OIIO::simd::vbool4 quiet_centres(const SampleTile& tile,
                                     const size_t centre[4], bool contiguous,
                                     const CentreSetups& setups,
                                     const QuietBelow& quiet) const;
    /// quiet_centres()'s per-centre proof over `window`.
    OIIO::simd::vbool4 quiet_by_centre(const SampleTile& tile,
                                       const size_t centre[4], bool contiguous,
                                       const CentreSetups& setups,
                                       const QuietWindow& window,
                                       const glm::vec3& origin) const;
    /// The line alpha at four centre pixels (tile indices); `lanes` of
    /// them are in the frame. `contiguous`: the centres are side by side.
    OIIO::simd::vfloat4 line_alpha4(const SampleTile& tile,
                                    const std::vector<int>& tap_offsets,
                                    const size_t centre[4], bool contiguous,
                                    int lanes, QuietBelow quiet) const;
    /// The line alpha of the four pixels (x .. x+3, y): at the pixels, or
    /// with the wobble at the points the noise moves them to, bilinear
    /// between the four pixels around each point, so a line moves
    /// smoothly as the noise does, not a whole pixel at a time.
    OIIO::simd::vfloat4 pixel_alpha4(const GBuffer& gb, const SampleTile& tile,
                                     const std::vector<int>& tap_offsets, int x,
                                     int y, int lanes, QuietBelow quiet) const;
    /// The line alpha of every pixel of `area`, row by row, in the
    /// scratch's buffer: tile by tile, four pixels at a time.
    const ScratchVector<float>& line_alphas(const GBuffer& gb,
                                            const Region& area,
                                            OutlineScratch& buffers) const;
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
    void prepare_contours(const GBufferSurvey& survey,
                          const WarningSink& warnings);
    void warn_missing_normals(const GBuffer& gb,
                              const WarningSink& warnings) const;
    /// Resolve the scene-unit distances of units=relative from the frame.
    /// Warn where an ID pass holds many unknown IDs (values between
    /// indices), or one kind of ID edge alone would ink over a quarter of
    /// the surfaces (see frame_setup.cpp).
    void warn_flooding_ids(const GBufferSurvey& survey,
                           const WarningSink& warnings) const;
    void resolve_relative_units(const GBufferSurvey& survey,
                                const WarningSink& warnings);

    const OutlineParams m_p; ///< as the user set them
    /// Inner contours are drawn (outline.contour_weight > 0, and normals
    /// in the positions' space with a camera centre there: m_eye).
    bool m_contours = false;
    glm::vec3 m_eye{0.0f};
    /// The light that weighs the line (outline.light_weight > 0 only).
    Lighting m_light;
    bool m_light_weighted = false;
    /// The depths and distances the frame uses, in scene units: the user's
    /// own (units=scene), or resolved from the frame's depth
    /// (units=relative), never written over the user's.
    struct SceneUnits {
        float near, far, min_distance, max_distance;
    };
    SceneUnits m_units{};
    // Resolved in prepare().
    std::vector<Tap> m_taps;
    /// The reach (pixels on each axis) of every tap of a line no wider
    /// than at the near depth, which most centres' lines are.
    int m_short_reach = 0;
    // Positions rebuilt from depth when the file has none.
    bool m_rebuild = false;
    float m_centre_x = 0, m_centre_y = 0, m_depth_to_camera = 0;
    PerlinNoise m_noise;
    glm::vec3 m_color{};
    float m_cos_min_crease = 1, m_cos_max_crease = 1;
    bool m_has_depth = false, m_has_normal = false, m_has_object = false,
         m_has_material = false;
    float m_max_width_factor = 1;
    float m_log_depth_range = 0; ///< log(far / near)
    /// Thresholds are min_gap and max_gap times each pixel's depth.
    bool m_relative_gaps = false;
    bool m_relative_noise = false; ///< surface noise frequency from depth
};

} // namespace comicpass::outline
