// comicpass tests: the outline's edges chained into strokes, on synthetic
// G-buffers with known silhouettes and on Blender's renders.
#include <array>
#include <cmath>
#include <cstring>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/plan.h>

#include "gbuffer/gbuffer_file.h"
#include "strokes/strokes.h"

#include "strokes_testkit.h"
#include "synthetic.h"

using namespace comicpass;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

ParamSet params_with(const Settings& sets)
{
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "test");
    return params;
}

StrokeParams stroke_params(const ParamSet& params)
{
    return stroke_table().resolve(params);
}

bool same_bits(const EdgeCrossing& a, const EdgeCrossing& b)
{
    const auto bits = [](const EdgeCrossing& c) {
        return std::array<float, 7>{c.strength, c.width, c.depth,    c.object,
                                    c.material, c.light, c.curvature};
    };
    const std::array<float, 7> fa = bits(a), fb = bits(b);
    return a.x == b.x && a.y == b.y && a.axis == b.axis && a.kind == b.kind &&
           a.front == b.front &&
           std::memcmp(fa.data(), fb.data(), sizeof fa) == 0;
}

} // namespace

TEST(LineStrokes, ASphereIsOneClosedSilhouette)
{
    const GBuffer gb = testkit::render(testkit::sphere_scene(0.6f), 200, 150);
    const ParamSet params = params_with({});
    const std::vector<EdgeCrossing> crossings =
        testkit::frame_crossings(gb, Plan({"outline"}, params));
    ASSERT_FALSE(crossings.empty());
    for (const EdgeCrossing& c : crossings)
        EXPECT_EQ(c.kind, EdgeKind::Silhouette) << c.x << "," << c.y;
    const std::vector<Stroke> strokes =
        chain_strokes(crossings, gb.data_window(), stroke_params(params));
    ASSERT_EQ(strokes.size(), 1u);
    const Stroke& s = strokes[0];
    EXPECT_TRUE(s.closed);
    EXPECT_EQ(s.kind, EdgeKind::Silhouette);
    // On the circle the sphere's edge draws, centred in the frame, at
    // sub-pixel precision (the chained cracks' middles alone are up to
    // half a pixel off it).
    const glm::vec2 centre(100.0f, 75.0f);
    float lo = 1e9f, hi = 0;
    for (const StrokePoint& p : s.points) {
        lo = std::min(lo, glm::distance(p.position, centre));
        hi = std::max(hi, glm::distance(p.position, centre));
    }
    std::printf("sphere: %zu points, %.3f to %.3f px from the centre\n",
                s.points.size(), double(lo), double(hi));
    EXPECT_GT(lo, 30.0f);
    EXPECT_LT(hi - lo, 0.3f);
}

TEST(LineStrokes, SameForAnyThreadCountRegionAndStrip)
{
    GBufferFile file =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/crowd.exr");
    const ParamSet params = params_with({});
    const Plan plan({"outline"}, params);
    const GBuffer gb = testkit::decode_for(plan, file, file.map_aovs({}));
    const std::vector<EdgeCrossing> one = testkit::frame_crossings(gb, plan, 1,
                                                                   16),
                                    many = testkit::frame_crossings(gb, plan, 2,
                                                                    64, 37);
    ASSERT_EQ(one.size(), many.size());
    for (size_t i = 0; i < one.size(); ++i)
        ASSERT_TRUE(same_bits(one[i], many[i]))
            << "crossing " << i << " at " << one[i].x << "," << one[i].y
            << " axis " << int(one[i].axis) << " / " << many[i].x << ","
            << many[i].y << " axis " << int(many[i].axis);
    const StrokeParams sp = stroke_params(params);
    const std::vector<Stroke> a = chain_strokes(one, gb.data_window(), sp),
                              b = chain_strokes(many, gb.data_window(), sp);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].points.size(), b[i].points.size());
        for (size_t k = 0; k < a[i].points.size(); ++k)
            ASSERT_EQ(a[i].points[k].position, b[i].points[k].position);
    }
}

namespace {

/// A wall facing the camera whose right half steps back by a depth that
/// grows down the frame from nothing at the top: an occlusion edge that
/// starts freely part-way down and runs out of the frame at the bottom.
GBuffer growing_step()
{
    testkit::Scene scene;
    testkit::Primitive wall{testkit::Primitive::Plane, {0, 0, -10}, {0, 0, 1}};
    scene.primitives = {wall};
    GBuffer gb = testkit::render(scene, 160, 120);
    for (int y = 0; y < 120; ++y)
        for (int x = 80; x < 160; ++x) {
            float* depth = gb.at(Role::Depth, x, y);
            const float step = 1.2f * float(y) / 120.0f;
            const float scale = (*depth + step) / *depth;
            float* p = gb.at(Role::Position, x, y);
            for (int k = 0; k < 3; ++k)
                p[k] *= scale;
            *depth += step;
        }
    return gb;
}

} // namespace

TEST(LineStrokes, TaperOnlyAtAFreeEnd)
{
    const GBuffer gb = growing_step();
    const ParamSet params = params_with({{"outline.light_weight", "0"}});
    const StrokeParams sp = stroke_params(params);
    const std::vector<Stroke> strokes =
        chain_strokes(testkit::frame_crossings(gb, Plan({"outline"}, params)),
                      gb.data_window(), sp);
    ASSERT_EQ(strokes.size(), 1u);
    const Stroke& s = strokes[0];
    // Top down: it starts where the step grows into a line, and leaves
    // the frame at the bottom.
    const bool downwards =
        s.points.front().position.y < s.points.back().position.y;
    EXPECT_EQ(downwards ? s.start : s.end, StrokeEnd::Free);
    EXPECT_EQ(downwards ? s.end : s.start, StrokeEnd::Frame);
    EXPECT_NEAR(s.points.front().position.x, 80.0f, 0.01f);
    const std::vector<float> w = stroke_widths(s, sp);
    const float free_end = downwards ? w.front() : w.back(),
                frame_end = downwards ? w.back() : w.front(),
                middle = w[w.size() / 2];
    std::printf("widths: free end %.3f, middle %.3f, frame edge %.3f px\n",
                double(free_end), double(middle), double(frame_end));
    // The line fades in where the step starts (a faint edge draws a
    // narrower stroke), and the taper narrows it to end_width of that.
    StrokeParams flat = sp;
    flat.taper = 0;
    const std::vector<float> untapered = stroke_widths(s, flat);
    const float look_at_free_end =
        downwards ? untapered.front() : untapered.back();
    EXPECT_NEAR(free_end / look_at_free_end, sp.end_width, 1e-3f);
    EXPECT_LT(free_end / middle, sp.end_width);
    // No taper at the frame's edge: the look's width there, about the
    // middle's.
    EXPECT_FLOAT_EQ(frame_end,
                    downwards ? untapered.back() : untapered.front());
    EXPECT_NEAR(frame_end / middle, 1.0f, 0.05f);
}

TEST(LineStrokes, InteriorLinesThinnerThanSilhouettes)
{
    Stroke s;
    s.closed = true;
    for (EdgeKind kind : {EdgeKind::Silhouette, EdgeKind::Crease,
                          EdgeKind::Contour, EdgeKind::Occlusion}) {
        StrokePoint p;
        p.position = glm::vec2(float(s.points.size()), 0.0f);
        p.width = 2.0f;
        p.kind = kind;
        s.points.push_back(p);
    }
    const StrokeParams sp = stroke_params(params_with({}));
    const std::vector<float> w = stroke_widths(s, sp);
    EXPECT_FLOAT_EQ(w[0], 2.0f);
    EXPECT_FLOAT_EQ(w[1], 2.0f * sp.interior);
    EXPECT_FLOAT_EQ(w[2], 2.0f * sp.interior);
    EXPECT_FLOAT_EQ(w[3], 2.0f);
    EXPECT_LT(sp.interior, 1.0f);
}

TEST(LineStrokes, OccludedLinesEndAtTheirOccluderWithoutTaper)
{
    // A sphere in front of a box: the box's silhouette runs behind the
    // sphere, and ends against it where it does.
    testkit::Scene scene;
    testkit::Primitive box{
        testkit::Primitive::Box, {-2.0f, -1.0f, -12.0f}, {1.0f, 1.0f, -10.0f}};
    box.id = 1;
    testkit::Primitive ball{testkit::Primitive::Sphere, {1.0f, 0.0f, -6.0f}};
    ball.radius = 1.0f;
    ball.id = 2;
    scene.primitives = {box, ball};
    const GBuffer gb = testkit::render(scene, 240, 160);
    const ParamSet params = params_with({});
    const std::vector<Stroke> strokes =
        chain_strokes(testkit::frame_crossings(gb, Plan({"outline"}, params)),
                      gb.data_window(), stroke_params(params));
    ASSERT_FALSE(strokes.empty());
    int junctions = 0, free_ends = 0;
    for (const Stroke& s : strokes) {
        if (s.closed)
            continue;
        junctions +=
            (s.start == StrokeEnd::Junction) + (s.end == StrokeEnd::Junction);
        free_ends += (s.start == StrokeEnd::Free) + (s.end == StrokeEnd::Free);
    }
    std::printf("%zu strokes: %d junction ends, %d free ends\n", strokes.size(),
                junctions, free_ends);
    EXPECT_GE(junctions, 2);
    EXPECT_EQ(free_ends, 0);
    // One object per stroke, and both objects have strokes.
    bool box_lines = false, ball_lines = false;
    for (const Stroke& s : strokes) {
        box_lines |= s.object == 1.0f;
        ball_lines |= s.object == 2.0f;
    }
    EXPECT_TRUE(box_lines);
    EXPECT_TRUE(ball_lines);
}

TEST(LineStrokes, StableUnderASmallOrbit)
{
    // Blender's orbit: the camera turns 3 degrees about the scene a frame.
    // The strokes' line, its length drawn, holds from frame to frame.
    // (Their number holds less well: a line that a pixel's noise cuts in
    // two in one frame is one stroke in the next; see docs/STROKES.md.)
    std::vector<double> lengths;
    for (int frame = 1; frame <= 6; ++frame) {
        const std::string path =
            std::string(COMICPASS_TESTDATA "/blender/motion/orbit_000") +
            std::to_string(frame) + ".exr";
        const std::vector<Stroke> strokes = testkit::strokes_of(path);
        double length = 0;
        for (const Stroke& s : strokes)
            length += s.length();
        lengths.push_back(length);
        std::printf("orbit frame %d: %zu strokes, %.0f px of line\n", frame,
                    strokes.size(), length);
    }
    for (size_t i = 1; i < lengths.size(); ++i)
        EXPECT_LE(std::abs(lengths[i] - lengths[i - 1]) / lengths[i - 1], 0.10)
            << "frames " << i << " to " << i + 1;
}

namespace {

/// The outline's brushed strokes (outline.style=strokes, with `sets`) on
/// `gb`: its mask, row-major.
std::vector<float> brushed_ink(const GBuffer& gb, const Settings& sets)
{
    Settings all = {{"outline.style", "strokes"}};
    all.insert(all.end(), sets.begin(), sets.end());
    const ParamSet params = params_with(all);
    const Plan plan({"outline"}, params);
    const Canvas frame = testkit::run_plan_with_strokes(plan, params, gb, 2);
    const PixelVector& mask = frame.mask_pixels(0);
    return std::vector<float>(mask.begin(), mask.end());
}

/// Ink in row y: the width the line draws across it, in pixels.
float row_ink(const std::vector<float>& ink, int width, int y)
{
    float sum = 0;
    for (int x = 0; x < width; ++x)
        sum += ink[size_t(y) * size_t(width) + size_t(x)];
    return sum;
}

} // namespace

TEST(LineStrokes, BrushedStrokesTaperAtTheirFreeEndOnly)
{
    // The growing step's line, brushed, without the pressure's waves: the
    // ink across it where it starts freely, against its middle and where
    // it leaves the frame.
    const GBuffer gb = growing_step();
    const int w = gb.width(), h = gb.height();
    const std::vector<float> ink = brushed_ink(
        gb, {{"stroke.pressure", "0"}, {"outline.light_weight", "0"}});
    int top = 0;
    while (top < h && row_ink(ink, w, top) < 0.05f)
        ++top;
    ASSERT_LT(top, h / 2) << "the line starts part-way down";
    const float start = row_ink(ink, w, top + 1),
                middle = row_ink(ink, w, (top + h) / 2),
                bottom = row_ink(ink, w, h - 1);
    std::printf("ink across the line: %.3f px at its free end (row %d), "
                "%.3f in the middle, %.3f at the frame's edge\n",
                double(start), top + 1, double(middle), double(bottom));
    EXPECT_LT(start, 0.5f * middle);
    EXPECT_NEAR(bottom / middle, 1.0f, 0.1f);
}

TEST(LineStrokes, BrushPressureFollowsTheSurfaceAndBoilsOnSteps)
{
    // A sphere: its silhouette's width varies along it, the same at a
    // frame number of the same boil step, anew at the next.
    GBuffer gb = testkit::render(testkit::sphere_scene(0.6f), 200, 150);
    const Settings boil = {{"outline.boil", "2"}};
    const auto at_frame = [&](int frame) {
        gb.frame_number = frame;
        return brushed_ink(gb, boil);
    };
    const std::vector<float> f2 = at_frame(2), f3 = at_frame(3),
                             f4 = at_frame(4);
    gb.frame_number = 2;
    const std::vector<float> even = brushed_ink(gb, {{"stroke.pressure", "0"}});
    double varied = 0, held = 0, boiled = 0;
    for (size_t i = 0; i < f2.size(); ++i) {
        varied += std::abs(f2[i] - even[i]);
        held += std::abs(f2[i] - f3[i]);
        boiled += std::abs(f2[i] - f4[i]);
    }
    std::printf("ink changed by the pressure %.1f px, frame 2 to 3 %.1f, "
                "2 to 4 %.1f\n",
                varied, held, boiled);
    EXPECT_GT(varied, 20.0);
    EXPECT_EQ(held, 0.0);
    EXPECT_GT(boiled, 10.0);
}

TEST(LineStrokes, ABrushTextureIsLaidAlongTheStroke)
{
    // A brush of 8x4 texels, white but for two black columns: along the
    // growing step's line, a gap every two widths of the line.
    const std::string png = testkit::temp_path("brush_gap.png");
    OIIO::ImageBuf brush(OIIO::ImageSpec(8, 4, 1, OIIO::TypeDesc::UINT8));
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 8; ++x) {
            const float v = (x == 3 || x == 4) ? 0.0f : 1.0f;
            brush.setpixel(x, y, &v, 1);
        }
    ASSERT_TRUE(brush.write(png)) << brush.geterror();
    const GBuffer gb = growing_step();
    const int w = gb.width(), h = gb.height();
    const Settings solid = {{"stroke.pressure", "0"},
                            {"outline.light_weight", "0"}};
    Settings textured = solid;
    textured.push_back({"stroke.brush", png});
    const std::vector<float> plain = brushed_ink(gb, solid),
                             laid = brushed_ink(gb, textured);
    float least = 1e9f, most = 0, least_plain = 1e9f;
    for (int y = h / 2; y < h - 4; ++y) {
        least = std::min(least, row_ink(laid, w, y));
        most = std::max(most, row_ink(laid, w, y));
        least_plain = std::min(least_plain, row_ink(plain, w, y));
    }
    std::printf("ink across the line with the brush: %.3f to %.3f px; "
                "without, at least %.3f\n",
                double(least), double(most), double(least_plain));
    EXPECT_LT(least, 0.2f * least_plain);
    EXPECT_GT(most, 0.9f * least_plain);
    // A brush that is not a PNG is refused, naming it.
    EXPECT_NE(testkit::error_of([&] {
                  brushed_ink(gb, {{"stroke.brush",
                                    COMICPASS_TESTDATA "/blender/shapes.exr"}});
              }).find("stroke.brush"),
              std::string::npos);
}
