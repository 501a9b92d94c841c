// comicpass tests: patterns under camera motion. Blender sequences of the
// static shapes scene with a moving camera (testdata/blender/motion: an
// orbit of 3 degrees a frame and a dolly from 8 m to 4 m, each frame's
// world-to-NDC matrix in its Note attribute). Each pixel of frame t+1 is
// reprojected into frame t by its world position; where the surface is
// visible in both, a pattern stuck to the surface changes only by
// resampling.
#include <cmath>
#include <sstream>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include <comicpass/plan.h>

#include "gbuffer/gbuffer_file.h"

#include "shading_testkit.h"
#include "strokes_testkit.h"
#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

struct MotionFrame {
    int width = 0, height = 0;
    std::vector<glm::vec3> position;
    std::vector<float> alpha, ink; // coverage, and masks.shade
    glm::mat4 world_to_ndc{1.0f};

    size_t index(int x, int y) const
    {
        return size_t(y) * size_t(width) + size_t(x);
    }
    float ink_at(float fx, float fy) const // bilinear, pixel centres at .5
    {
        const float x = fx - 0.5f, y = fy - 0.5f;
        const int x0 = std::clamp(int(std::floor(x)), 0, width - 2),
                  y0 = std::clamp(int(std::floor(y)), 0, height - 2);
        const float tx = std::clamp(x - float(x0), 0.0f, 1.0f),
                    ty = std::clamp(y - float(y0), 0.0f, 1.0f);
        const auto at = [&](int dx, int dy) {
            return ink[index(x0 + dx, y0 + dy)];
        };
        return (at(0, 0) * (1 - tx) + at(1, 0) * tx) * (1 - ty) +
               (at(0, 1) * (1 - tx) + at(1, 1) * tx) * ty;
    }
};

std::string motion_path(const std::string& move, int frame)
{
    char name[64];
    std::snprintf(name, sizeof name, "/blender/motion/%s_%04d.exr",
                  move.c_str(), frame);
    return COMICPASS_TESTDATA + std::string(name);
}

// Frame `frame` of `move`, with the shade pass's ink under `sets`;
// without its UV pass when `drop_uv`.
MotionFrame render_motion(const std::string& move, int frame,
                          const Settings& sets, bool drop_uv = false,
                          const std::string& pass = "shade")
{
    ParamSet params(all_param_defs());
    // Phong light (no sampling noise) low enough for hatching to cover
    // much of the frame.
    params.set("light.source", "phong", "test");
    params.set("light.threshold", "0.7", "test");
    for (const auto& [key, value] : sets)
        params.set(key, value, "test");
    const Plan plan({"flat", pass}, params);
    const GBufferFile file = GBufferFile::open(motion_path(move, frame));
    const AovMapping mapping = file.map_aovs({});
    std::vector<RoleRequest> roles =
        plan.roles_to_decode(file.name(), file.channels(), mapping);
    roles.push_back({Role::Position, Storage::Float});
    roles.push_back({Role::Alpha, Storage::Float});
    GBuffer gb = file.decoder(mapping, roles).read_all();
    gb.frame_number = frame;
    MotionFrame f;
    f.width = gb.data_window().width();
    f.height = gb.data_window().height();
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            f.position.push_back(gb.vec3(Role::Position, x, y));
            f.alpha.push_back(*gb.at(Role::Alpha, x, y));
        }
    if (drop_uv)
        gb.plane(Role::Uv) = RolePlane();
    const Canvas comic = run_plan_with_strokes(plan, params, gb, 2);
    const PixelVector& ink = comic.mask_pixels(mask_index(comic, pass));
    f.ink.assign(ink.begin(), ink.begin() + long(f.width * f.height));

    std::istringstream note(gb.metadata.string("Note"));
    std::string tag;
    note >> tag;
    EXPECT_EQ(tag, "world_to_ndc");
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            note >> f.world_to_ndc[c][r]; // row-major text, column-major glm
    return f;
}

// Mean absolute change of ink between frames a (earlier) and b, over the
// pixels of b whose surface is also visible in a.
double temporal_error(const MotionFrame& a, const MotionFrame& b)
{
    double sum = 0;
    size_t n = 0;
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) {
            const size_t i = b.index(x, y);
            if (b.alpha[i] < 0.999f)
                continue;
            const glm::vec4 clip = a.world_to_ndc * glm::vec4(b.position[i], 1);
            if (!(clip.w > 0))
                continue;
            const float fx = (clip.x / clip.w * 0.5f + 0.5f) * float(a.width),
                        fy = (0.5f - clip.y / clip.w * 0.5f) * float(a.height);
            const int ax = int(fx), ay = int(fy);
            if (fx < 1 || fy < 1 || ax >= a.width - 1 || ay >= a.height - 1)
                continue;
            const size_t j = a.index(ax, ay);
            // Visible in a: the surface a sees there is the same point.
            if (a.alpha[j] < 0.999f ||
                glm::length(a.position[j] - b.position[i]) > 0.01f * clip.w)
                continue;
            sum += std::abs(double(b.ink[i]) - double(a.ink_at(fx, fy)));
            ++n;
        }
    EXPECT_GT(n, size_t(b.width * b.height / 4));
    return n ? sum / double(n) : 1.0;
}

// Ink edges (0.5 crossings) per surface pixel, along rows and columns, of
// a frame hatched all over at one line width: the reciprocal of the
// pattern's screen pitch, up to a constant.
double line_frequency(const MotionFrame& f)
{
    size_t crossings = 0, surface = 0;
    for (int y = 0; y + 1 < f.height; ++y)
        for (int x = 0; x + 1 < f.width; ++x) {
            const size_t i = f.index(x, y);
            if (f.alpha[i] < 0.999f || f.alpha[f.index(x + 1, y)] < 0.999f ||
                f.alpha[f.index(x, y + 1)] < 0.999f)
                continue;
            ++surface;
            const bool in = f.ink[i] > 0.5f;
            crossings += in != (f.ink[f.index(x + 1, y)] > 0.5f);
            crossings += in != (f.ink[f.index(x, y + 1)] > 0.5f);
        }
    return surface ? double(crossings) / double(surface) : 0.0;
}

struct MotionScore {
    double error = 0;       ///< mean over the frame pairs
    double pitch_ratio = 1; ///< screen pitch, last frame over first
};

// The mean temporal error of `pass`'s mask over the sequence.
double sequence_error(const std::string& move, const Settings& sets,
                      bool drop_uv, const std::string& pass)
{
    std::vector<MotionFrame> frames;
    for (int f = 1; f <= 6; ++f)
        frames.push_back(render_motion(move, f, sets, drop_uv, pass));
    double error = 0;
    for (size_t f = 1; f < frames.size(); ++f)
        error += temporal_error(frames[f - 1], frames[f]);
    return error / double(frames.size() - 1);
}

MotionScore score(const std::string& move, const Settings& sets,
                  bool drop_uv = false)
{
    MotionScore s;
    s.error = sequence_error(move, sets, drop_uv, "shade");
    // The pitch: every surface in shadow, single lines of half the period.
    Settings even = sets;
    even.insert(even.end(), {{"light.threshold", "10"},
                             {"shade.crosshatch", "false"},
                             {"shade.max_ink", "0.5"},
                             {"shade.growth", "100"}});
    s.pitch_ratio = line_frequency(render_motion(move, 1, even, drop_uv)) /
                    line_frequency(render_motion(move, 6, even, drop_uv));
    return s;
}

} // namespace

TEST(Motion, PatternsStayOnTheSurface)
{
    // Measured on this machine (session 9), temporal error / pitch ratio
    // last over first frame:
    //   orbit: object 0.0117 / 0.98 (no UV 0.0106 / 0.98), uv 0.0111 /
    //   0.98, screen 0.0357
    //   dolly: object 0.0366 / 0.93 (no UV 0.0350 / 1.05), uv 0.0306 /
    //   1.37, screen 0.0872
    //   (session 6, the octave level from the UV's area and one-sided
    //   derivatives: orbit 0.0131, dolly 0.0394; before the octaves, a
    //   per-frame repeat per object: orbit 0.0183, dolly 0.0850 / 1.62.
    //   The UV's least stretch alone gives 0.0114 and 0.0348 but hatches
    //   a floor seen at a grazing angle twice as densely across.)
    // A pitch held on screen must add lines as the camera nears: from one
    // octave to the next at least the ink fraction of the hatching changes,
    // however the two are blended, where UV space only resamples as its
    // pitch grows; so on the dolly the default stays above UV space.
    for (const std::string move : {"orbit", "dolly"}) {
        const MotionScore object = score(move, {});
        const MotionScore uv = score(move, {{"shade.space", "uv"}});
        const MotionScore screen = score(move, {{"shade.space", "screen"}});
        const MotionScore no_uv = score(move, {}, true);
        std::printf("%s: temporal error object %.4f (no UV %.4f) uv %.4f "
                    "screen %.4f; pitch last/first object %.2f (no UV %.2f) "
                    "uv %.2f screen %.2f\n",
                    move.c_str(), object.error, no_uv.error, uv.error,
                    screen.error, object.pitch_ratio, no_uv.pitch_ratio,
                    uv.pitch_ratio, screen.pitch_ratio);
        EXPECT_LE(object.error, (move == "orbit" ? 1.08 : 1.25) * uv.error)
            << move;
        EXPECT_LE(object.error, 0.5 * screen.error) << move;
        EXPECT_LE(no_uv.error, 0.6 * screen.error) << move;
        EXPECT_NEAR(object.pitch_ratio, 1.0, 0.3) << move;
        EXPECT_NEAR(no_uv.pitch_ratio, 1.0, 0.3) << move;
        if (move == "dolly")
            // The camera halves its distance to the objects (less to the
            // far floor): UV space's pitch grows with it.
            EXPECT_GT(uv.pitch_ratio, 1.3);
    }
}

TEST(Motion, SurfaceWobbleStaysOnTheSurface)
{
    // Measured (session 12), outline mask temporal error:
    //   orbit: no wobble 0.022630, surface 0.022636, screen 0.022654
    //   dolly: no wobble 0.027051, surface 0.026868, screen 0.029388
    //   (session 7, two octaves cross-faded: orbit surface 0.02266, dolly
    //   0.02754; session 6, lookups moved by whole pixels: orbit 0.0251,
    //   dolly 0.0317; before the octaves, with a per-frame reference
    //   depth: dolly 0.0367.) The lookups are bilinear between the four
    //   pixels around the wobbled point, so a line moves as smoothly as the
    //   noise, and the noise's octaves are weighted over four of them, so
    //   each weight moves little as the depth changes.
    for (const std::string move : {"orbit", "dolly"}) {
        const double none = sequence_error(move, {}, false, "outline");
        const double surface = sequence_error(
            move, {{"outline.distortion", "1.5"}}, false, "outline");
        const double screen =
            sequence_error(move,
                           {{"outline.distortion", "1.5"},
                            {"outline.distortion_space", "screen"}},
                           false, "outline");
        std::printf("%s outline: temporal error no wobble %.5f, surface %.5f, "
                    "screen %.5f\n",
                    move.c_str(), none, surface, screen);
        EXPECT_LE(surface, 1.01 * screen) << move;
        // As stable as no wobble at all, to 0.1 %.
        EXPECT_LE(surface, 1.001 * none) << move;
    }
}

TEST(Motion, InnerContoursAndLightWeightDoNotFlicker)
{
    // The outline mask's temporal error with inner contours and line
    // weight from the light (the defaults) against lines of one width at
    // position, crease and ID edges only (before them): at most 5% more.
    // Measured (session 15): orbit 0.02263 before, 0.02386 with contours
    // alone (they add ink, and the error is per surface pixel), 0.02088
    // with both (lit lines are thinner); dolly 0.02705, 0.02834, 0.02686.
    for (const std::string move : {"orbit", "dolly"}) {
        const double before = sequence_error(
            move,
            {{"outline.contour_weight", "0"}, {"outline.light_weight", "0"}},
            false, "outline");
        const double contours = sequence_error(
            move, {{"outline.light_weight", "0"}}, false, "outline");
        const double both = sequence_error(move, {}, false, "outline");
        std::printf("%s outline: temporal error before %.5f, with contours "
                    "%.5f, and light weight %.5f\n",
                    move.c_str(), before, contours, both);
        EXPECT_LE(both, 1.05 * before) << move;
    }
}

TEST(Motion, StrokesStayOnTheSurface)
{
    // The tonal art map's strokes in the same octaves as the hatching's
    // lines: a temporal error at most 1.1 times the lines'.
    for (const std::string move : {"orbit", "dolly"}) {
        const double lines = sequence_error(move, {}, false, "shade");
        const double strokes =
            sequence_error(move, {{"shade.style", "strokes"}}, false, "shade");
        std::printf("%s shade: temporal error lines %.5f, strokes %.5f\n",
                    move.c_str(), lines, strokes);
        EXPECT_LE(strokes, 1.1 * lines) << move;
    }
}

TEST(Motion, BrushedStrokesAreAsStableAsTheLines)
{
    // The outline as brushed strokes, without boil: a temporal error at
    // most 1.1 times the raster lines'.
    for (const std::string move : {"orbit", "dolly"}) {
        const double lines = sequence_error(move, {}, false, "outline");
        const double strokes = sequence_error(
            move, {{"outline.style", "strokes"}}, false, "outline");
        std::printf("%s outline: temporal error lines %.5f, brushed strokes "
                    "%.5f\n",
                    move.c_str(), lines, strokes);
        EXPECT_LE(strokes, 1.1 * lines) << move;
    }
}
