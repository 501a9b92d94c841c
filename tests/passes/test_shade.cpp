// comicpass tests: the shade pass (two-tone hatching, cel bands, Phong).
#include <array>
#include <cmath>
#include <cstring>
#include <set>

#include <glm/gtc/type_ptr.hpp>

#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/plan.h>

#include "gbuffer/camera.h"
#include "gbuffer/gbuffer_file.h"
#include "gbuffer/survey.h"
#include "passes/common/pattern.h"
#include "pipeline/prepared_passes.h"

#include "shading_testkit.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(Shade, LitPixelsKeepTheAlbedo)
{
    GBuffer gb = card(64, 64, 64, [](int, int) { return 0.8f; });
    Canvas f = run(gb, {"flat", "shade"}, {});
    int m = mask_index(f, "shade");
    for (float v : f.mask_pixels(m))
        ASSERT_EQ(v, 0.0f);
    EXPECT_FLOAT_EQ(f.rgba(10, 10)[0], 1.0f);
}

TEST(Shade, PaperLineWidthFormula)
{
    // Paper settings (uv space, no antialiasing, black lines to full
    // width): the ink fraction over whole periods is the line width.
    for (float I : {0.0f, 0.05f, 0.12f, 0.2f, 0.3f}) {
        for (float growth : {1.0f, 2.5f}) {
            GBuffer gb = card(200, 200, 200, [&](int, int) { return I; });
            Canvas f = run(gb, {"flat", "shade"},
                           {{"shade.space", "uv"},
                            {"shade.density", "4"},
                            {"shade.antialias", "false"},
                            {"shade.max_ink", "1"},
                            {"shade.crosshatch", "false"},
                            {"shade.growth", std::to_string(growth)}});
            double cov = mean_mask(f, mask_index(f, "shade"), 0, 200, 0, 200);
            EXPECT_NEAR(cov, paper_width(I, 0.35f, growth), 0.03)
                << "I=" << I << " growth=" << growth;
        }
    }
}

TEST(Shade, ToneFallsMonotonicallyAndIsZeroAboveThreshold)
{
    // Intensity ramp across 20 columns of 16 px: 0 .. 0.5.
    GBuffer gb =
        card(320, 96, 96, [](int x, int) { return float(x / 16) * 0.025f; });
    for (const char* space : {"uv", "screen", "object"}) {
        Canvas f = run(gb, {"flat", "shade"}, {{"shade.space", space}});
        int m = mask_index(f, "shade");
        double prev = 2.0;
        for (int band = 0; band < 20; ++band) {
            double cov = mean_mask(f, m, band * 16, band * 16 + 16, 0, 96);
            float I = band * 0.025f;
            if (I > 0.35f)
                EXPECT_EQ(cov, 0.0) << space << " I=" << I;
            EXPECT_LE(cov, prev + 0.02) << space << " I=" << I;
            prev = cov;
        }
    }
}

TEST(Shade, AntialiasedThinLinesKeepTheirTone)
{
    // Thin lines (I just below the threshold) at a sub-pixel width: with
    // antialiasing the mean ink still matches the width.
    const float I = 0.3f;
    GBuffer gb = card(240, 240, 240, [&](int, int) { return I; });
    Settings s = {{"shade.space", "uv"},
                  {"shade.density", "30"},
                  {"shade.crosshatch", "false"},
                  {"shade.max_ink", "1"}};
    Canvas f = run(gb, {"flat", "shade"}, s);
    int m = mask_index(f, "shade");
    EXPECT_NEAR(mean_mask(f, m, 0, 240, 0, 240), paper_width(I, 0.35f, 1.0f),
                0.01);
    size_t partial = 0;
    for (float v : f.mask_pixels(m))
        partial += v > 0.02f && v < 0.98f;
    EXPECT_GT(partial, f.mask_pixels(m).size() / 4);
}

TEST(Shade, UvPatternFollowsTheSurface)
{
    // Shifting the UVs by exactly one period leaves the pattern unchanged.
    GBuffer a = card(100, 80, 100, [](int, int) { return 0.15f; });
    GBuffer b = a;
    RolePlane& uv = b.plane(Role::Uv);
    for (size_t i = 0; i < uv.pixels.size(); i += 2)
        uv.pixels[i] += 1.0f / 20.0f;
    Settings s = {{"shade.space", "uv"}, {"shade.density", "20"}};
    Canvas fa = run(a, {"flat", "shade"}, s), fb = run(b, {"flat", "shade"}, s);
    int m = mask_index(fa, "shade");
    for (size_t i = 0; i < fa.mask_pixels(m).size(); ++i)
        ASSERT_NEAR(fa.mask_pixels(m)[i], fb.mask_pixels(m)[i], 1e-4f);
    // And the dot grid too.
    GBuffer sa = card(
        100, 80, 100, [](int, int) { return 1.0f; },
        [](int x, int) { return x / 100.0f; });
    GBuffer sb = sa;
    RolePlane& uv2 = sb.plane(Role::Uv);
    for (size_t i = 1; i < uv2.pixels.size(); i += 2)
        uv2.pixels[i] += 1.0f / 25.0f;
    Settings d = {{"dots.space", "uv"}, {"dots.density", "25"}};
    Canvas da = run(sa, {"flat", "dots"}, d), db = run(sb, {"flat", "dots"}, d);
    int dm = mask_index(da, "dots");
    for (size_t i = 0; i < da.mask_pixels(dm).size(); ++i)
        ASSERT_NEAR(da.mask_pixels(dm)[i], db.mask_pixels(dm)[i], 1e-4f);
}

namespace {

// Mean pixel period of the hatching along the centre row of the object
// with id `id`: pixels between rising edges.
double measured_period(const Canvas& f, const GBuffer& gb, int mask, float id)
{
    std::vector<int> rises;
    for (int y = gb.height() / 2 - 3; y <= gb.height() / 2 + 3; ++y)
        for (int x = 1; x < gb.width(); ++x) {
            if (gb.at(Role::ObjectId, x, y)[0] != id ||
                gb.at(Role::ObjectId, x - 1, y)[0] != id)
                continue;
            float a = f.mask_pixels(mask)[size_t(y * gb.width() + x - 1)];
            float b = f.mask_pixels(mask)[size_t(y * gb.width() + x)];
            if (a < 0.5f && b >= 0.5f)
                rises.push_back(y * 10000 + x);
        }
    // Average spacing of consecutive rises on the same row.
    double sum = 0;
    int n = 0;
    for (size_t i = 1; i < rises.size(); ++i)
        if (rises[i] / 10000 == rises[i - 1] / 10000) {
            sum += rises[i] % 10000 - rises[i - 1] % 10000;
            ++n;
        }
    return n ? sum / n : 0;
}

} // namespace

TEST(Shade, ScreenAndObjectPitchIsTheSameOnSmallAndLargeSpheres)
{
    Scene s;
    s.camera = {{0, 0, 10}, {0, 0, 0}, 40.0f};
    s.primitives.push_back(
        {Primitive::Sphere, {-2.2f, 0, 0}, {}, 0.8f, 0, {1, 1, 1}, 1});
    s.primitives.push_back(
        {Primitive::Sphere, {1.6f, 0, 0}, {}, 2.0f, 0, {1, 1, 1}, 2});
    GBuffer gb = render(s, 400, 240);
    // Constant shadow so only the pattern varies.
    RolePlane& light = gb.plane(Role::DiffuseLight);
    std::fill(light.pixels.begin(), light.pixels.end(), 0.12f);
    for (const char* space : {"screen", "object", "uv"}) {
        Canvas f = run(gb, {"flat", "shade"},
                       {{"shade.space", space},
                        {"shade.crosshatch", "false"},
                        {"shade.density", "30"},
                        {"shade.pitch", "8"}});
        int m = mask_index(f, "shade");
        double small = measured_period(f, gb, m, 1),
               large = measured_period(f, gb, m, 2);
        ASSERT_GT(small, 0) << space;
        ASSERT_GT(large, 0) << space;
        if (std::string(space) == "uv")
            EXPECT_GT(large / small, 1.8) << "uv pitch follows the object size";
        else
            EXPECT_NEAR(large / small, 1.0, 0.2) << space;
    }
}

TEST(Shade, CrosshatchDarkensTheDeepestShadow)
{
    GBuffer gb = card(100, 100, 100, [](int, int) { return 0.05f; });
    Canvas one = run(gb, {"flat", "shade"}, {{"shade.crosshatch", "false"}});
    Canvas two = run(gb, {"flat", "shade"}, {{"shade.crosshatch", "true"}});
    int m = mask_index(one, "shade");
    EXPECT_GT(mean_mask(two, m, 0, 100, 0, 100),
              mean_mask(one, m, 0, 100, 0, 100) + 0.05);
}

TEST(Shade, BandsGiveNFlatTones)
{
    GBuffer gb = card(300, 10, 100, [](int x, int) { return x / 300.0f; });
    Canvas f = run(gb, {"flat", "shade"},
                   {{"shade.bands", "3"}, {"shade.band_softness", "0"}});
    std::set<int> levels;
    for (int x = 0; x < 300; ++x)
        levels.insert(int(std::lround(f.rgba(x, 5)[0] * 1000)));
    EXPECT_EQ(levels.size(), 3u);
    EXPECT_FLOAT_EQ(f.rgba(0, 5)[0], 0.35f);
    EXPECT_FLOAT_EQ(f.rgba(299, 5)[0], 1.0f);
}

TEST(Shade, DarkenInkUsesTheAlbedo)
{
    GBuffer gb = card(60, 60, 60, [](int, int) { return 0.0f; });
    Canvas f = run(gb, {"flat", "shade"},
                   {{"shade.ink_mode", "darken"},
                    {"shade.darken", "0.5"},
                    {"shade.max_ink", "1"}});
    EXPECT_NEAR(f.rgba(30, 30)[0], 0.5f, 1e-5f); // full ink: albedo * 0.5
}

TEST(Shade, PhongLightsFromTheNormalPass)
{
    GBuffer gb = render(sphere_scene(1.0f), 80, 60);
    Canvas f = run(gb, {"flat", "shade"},
                   {{"light.source", "phong"}, {"light.direction", "0,0,1"}});
    int m = mask_index(f, "shade");
    // Facing the light: lit; the rim, nearly perpendicular: hatched.
    double rim = 0, centre = 0;
    int rim_n = 0, centre_n = 0;
    for (int y = 0; y < 60; ++y)
        for (int x = 0; x < 80; ++x) {
            if (gb.at(Role::Alpha, x, y)[0] < 0.5f)
                continue;
            float nz = gb.at(Role::Normal, x, y)[2];
            float v = f.mask_pixels(m)[size_t(y * 80 + x)];
            if (nz < 0.3f) {
                rim += v;
                ++rim_n;
            } else if (nz > 0.9f) {
                centre += v;
                ++centre_n;
            }
        }
    ASSERT_GT(rim_n, 0);
    ASSERT_GT(centre_n, 0);
    EXPECT_EQ(centre, 0.0);
    EXPECT_GT(rim / rim_n, 0.02);
}

namespace {

// The monkey frame, every role as floats; without its UV pass if asked
// (so object space lays the pattern on the positions' projections).
GBuffer monkey_frame(bool uvs)
{
    GBuffer gb =
        read_all(std::string(COMICPASS_TESTDATA) + "/blender/monkey.exr");
    EXPECT_TRUE(gb.has(Role::Uv) && gb.has(Role::Position) &&
                gb.has(Role::ObjectId) && gb.has(Role::Normal));
    if (!uvs)
        gb.plane(Role::Uv) = RolePlane();
    return gb;
}

// The blend of four pixels at a time against the blend of each alone,
// from every starting column of `gb`: how many lanes differ in any bit.
size_t lanes_unlike_one_at_a_time(const GBuffer& gb, const PatternField& field)
{
    const auto same_bits = [](const auto& a, const auto& b) {
        static_assert(sizeof(a) == sizeof(b));
        return std::memcmp(&a, &b, sizeof(a)) == 0;
    };
    const Region& dw = gb.data_window();
    std::array<PatternBlend, 4> four;
    size_t differ = 0;
    for (int y = dw.ybegin; y < dw.yend; ++y)
        for (int x = dw.xbegin; x + 4 <= dw.xend; ++x) {
            field.at_run(gb, x, y, 4, four);
            for (int l = 0; l < 4; ++l) {
                const PatternBlend one = field.at(gb, x + l, y);
                const PatternBlend& lane = four[size_t(l)];
                bool same = lane.count == one.count && one.count > 0;
                for (int i = 0; same && i < one.count; ++i)
                    same = same_bits(lane.layouts[size_t(i)],
                                     one.layouts[size_t(i)]) &&
                           same_bits(lane.weights[size_t(i)],
                                     one.weights[size_t(i)]);
                differ += same ? 0 : 1;
            }
        }
    return differ;
}

} // namespace

// Four pixels at a time the pattern's field is the field a pixel at a
// time, bit for bit: on a Blender frame with UVs, positions, normals,
// object IDs, background and the frame's edges, from every starting
// column; on its UVs and on its positions' projections.
TEST(Shade, PatternFieldFourAtATimeIsOneAtATime)
{
    for (bool uvs : {true, false}) {
        const GBuffer gb = monkey_frame(uvs);
        PatternField field;
        const WarningList warnings;
        field.prepare(WholeGBufferSurvey(gb), PatternSpace::Object, 1.0f, 6.0f,
                      "shade.space", warnings);
        ASSERT_TRUE(field.four_at_a_time(gb));
        EXPECT_EQ(lanes_unlike_one_at_a_time(gb, field), 0u)
            << (uvs ? "on UVs" : "on positions");
    }
}

// Hatching four pixels at a time gives the bits of one at a time: a run
// over boxes that start 1, 2 and 3 columns in (so a pixel falls in another
// lane, or in the box's last pixels, which go one by one) paints what the
// whole frame's run paints there, on a Blender frame with UVs and without.
TEST(Shade, HatchingIsTheSameInEveryLane)
{
    for (bool uvs : {true, false}) {
        const GBuffer gb = monkey_frame(uvs);
        ParamSet params(all_param_defs());
        params.set("light.threshold", "0.8", "test"); // hatch most of it
        const Plan plan({"flat", "shade"}, params);
        const WarningList ignored;
        const Region& dw = gb.data_window();
        Canvas whole(dw, gb.display_window(), plan.pass_names(), true);
        plan.prepare(WholeGBufferSurvey(gb), default_color_management(),
                     ignored)
            .run_rows(gb, whole, 1);
        const int shade = mask_index(whole, "shade");
        size_t inked = 0;
        for (int start = 1; start <= 3; ++start) {
            const Region box(dw.xbegin + start, dw.xend - 2 * start, dw.ybegin,
                             dw.yend);
            Canvas part(dw, gb.display_window(), plan.pass_names(), true);
            plan.prepare(WholeGBufferSurvey(gb), default_color_management(),
                         ignored)
                .run_rows(gb, part, 1, &box);
            size_t differ = 0;
            for (int y = box.ybegin; y < box.yend; ++y)
                for (int x = box.xbegin; x < box.xend; ++x) {
                    const size_t i =
                        size_t(y - dw.ybegin) * size_t(dw.width()) +
                        size_t(x - dw.xbegin);
                    const float a = whole.mask_pixels(shade)[i],
                                b = part.mask_pixels(shade)[i];
                    differ += std::memcmp(&a, &b, sizeof a) != 0 ||
                              std::memcmp(whole.rgba(x, y), part.rgba(x, y),
                                          4 * sizeof(float)) != 0;
                    inked += a > 0.0f && a < 1.0f;
                }
            EXPECT_EQ(differ, 0u) << "box from column " << start
                                  << (uvs ? ", on UVs" : ", on positions");
        }
        // Antialiased ink on a tenth of the frame at least, three times.
        EXPECT_GT(inked, size_t(dw.npixels() / 10));
    }
}
