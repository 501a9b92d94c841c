// comicpass tests: the outline pass on synthetic G-buffers.
#include <cmath>
#include <cstring>

#include <limits>

#include <gtest/gtest.h>

#include <comicpass/plan.h>

#include "gbuffer/gbuffer_file.h"
#include "passes/common/taps.h"

#include "reference_outline.h"
#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

std::vector<float> outline_mask(const GBuffer& gb, const Settings& sets = {},
                                int threads = 0)
{
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "test");
    const Canvas frame = run_plan(Plan({"outline"}, params), gb, threads);
    return {frame.mask_pixels(0).begin(), frame.mask_pixels(0).end()};
}

float mask_at(const GBuffer& gb, const std::vector<float>& m, int x, int y)
{
    return m[size_t(y - gb.data_window().ybegin) * size_t(gb.width()) +
             size_t(x - gb.data_window().xbegin)];
}

// Shift every plane of `gb` right by `dx` pixels (filling with the
// background), as if the surface moved across the screen.
GBuffer shifted(const GBuffer& gb, int dx)
{
    GBuffer out(gb.data_window(), gb.display_window());
    for (Role r : all_roles()) {
        if (!gb.has(r))
            continue;
        RolePlane& p = out.allocate(r);
        const int n = p.channels;
        for (int y = 0; y < gb.height(); ++y)
            for (int x = 0; x < gb.width(); ++x)
                for (int c = 0; c < n; ++c) {
                    int sx = x - dx;
                    float v =
                        (sx >= 0 && sx < gb.width())
                            ? gb.plane(r)
                                  .pixels[size_t((y * gb.width() + sx) * n + c)]
                            : (r == Role::Depth ? 1e30f : 0.0f);
                    p.pixels[size_t((y * gb.width() + x) * n + c)] = v;
                }
    }
    return out;
}

} // namespace

TEST(Outline, SphereSilhouetteFoundInteriorEmpty)
{
    GBuffer gb = render(sphere_scene(1.0f), 120, 90);
    std::vector<float> m = outline_mask(gb);
    // Scan the centre row: the line sits inside the silhouette, on the
    // first sphere pixels, and nowhere else.
    const int y = 45;
    int first = -1, last = -1;
    for (int x = 0; x < 120; ++x)
        if (gb.at(Role::Alpha, x, y)[0] > 0.5f) {
            if (first < 0)
                first = x;
            last = x;
        }
    ASSERT_GT(first, 0);
    EXPECT_GT(mask_at(gb, m, first, y), 0.9f);
    EXPECT_GT(mask_at(gb, m, last, y), 0.9f);
    EXPECT_EQ(mask_at(gb, m, first - 1, y), 0.0f); // background stays clean
    for (int x = first + 4; x <= last - 4; ++x)
        EXPECT_EQ(mask_at(gb, m, x, y), 0.0f) << x;
    // Nothing in the empty corners.
    EXPECT_EQ(mask_at(gb, m, 2, 2), 0.0f);
}

TEST(Outline, BackgroundNeverOutlinesItself)
{
    Scene empty;
    GBuffer gb = render(empty, 40, 30);
    for (float v : outline_mask(gb))
        ASSERT_EQ(v, 0.0f);
    for (float v : outline_mask(gb, {{"outline.side", "both"}}))
        ASSERT_EQ(v, 0.0f);
}

TEST(Outline, GrazingPlaneInteriorHasNoLines)
{
    GBuffer gb = render(grazing_plane_scene(), 160, 90);
    std::vector<float> m =
        outline_mask(gb, {{"outline.depth_adaptive", "true"}});
    // Every plane pixel at least 3 px from the horizon (the silhouette)
    // must be clean.
    size_t interior = 0, lined = 0;
    for (int y = 0; y < 90; ++y)
        for (int x = 0; x < 160; ++x) {
            bool inside = true;
            for (int dy = -3; dy <= 3 && inside; ++dy)
                inside = y + dy >= 0 && y + dy < 90 &&
                         gb.at(Role::Alpha, x, y + dy)[0] > 0.5f;
            if (!inside)
                continue;
            ++interior;
            lined += mask_at(gb, m, x, y) > 0.01f;
        }
    EXPECT_GT(interior, 5000u);
    EXPECT_EQ(lined, 0u);
    // The paper's plain distance fills the far plane with lines: the
    // grazing-angle weakness this fixes.
    std::vector<float> paper =
        outline_mask(gb, {{"outline.metric", "distance"},
                          {"outline.depth_adaptive", "false"}});
    size_t paper_lined = 0;
    for (size_t i = 0; i < paper.size(); ++i)
        paper_lined += paper[i] > 0.5f;
    EXPECT_GT(paper_lined, 500u);
}

TEST(Outline, KernelTapCounts)
{
    for (int r = 1; r <= 4; ++r) {
        auto square = make_taps(KernelShape::Square, float(r));
        auto circle = make_taps(KernelShape::Circle, float(r));
        EXPECT_EQ(square.size() + 1, size_t((2 * r + 1) * (2 * r + 1))) << r;
        EXPECT_LT(circle.size(), square.size()) << r;
        for (size_t i = 1; i < circle.size(); ++i)
            EXPECT_LE(circle[i - 1].distance, circle[i].distance);
    }
}

TEST(Outline, NoGhostLinesOnThinObjects)
{
    // A cylinder about 3 px wide in front of a wall, with a wide kernel.
    GBuffer gb = render(thin_cylinder_scene(0.06f), 160, 120);
    std::vector<float> m = outline_mask(gb, {{"outline.radius", "6"}});
    size_t on_cylinder = 0;
    for (int y = 10; y < 110; ++y)
        for (int x = 0; x < 160; ++x) {
            bool cylinder = gb.at(Role::ObjectId, x, y)[0] == 2.0f;
            if (cylinder) {
                on_cylinder += mask_at(gb, m, x, y) > 0.5f;
                continue;
            }
            // The wall must stay clean unless it touches the cylinder.
            bool touches = false;
            for (int dx = -1; dx <= 1; ++dx)
                touches |= x + dx >= 0 && x + dx < 160 &&
                           gb.at(Role::ObjectId, x + dx, y)[0] == 2.0f;
            if (!touches)
                ASSERT_LT(mask_at(gb, m, x, y), 0.05f)
                    << "ghost at " << x << "," << y;
        }
    EXPECT_GT(on_cylinder, 100u);
}

TEST(Outline, AntialiasingGivesIntermediateAlphaOnDiagonals)
{
    Scene s;
    s.camera = {{0, 0, 5}, {0, 0, 0}, 40.0f};
    // A box rotated 30 degrees about the view axis is not representable
    // here, so use a large sphere: its silhouette runs at every angle.
    s.primitives.push_back(
        {Primitive::Sphere, {0, 0, 0}, {}, 1.2f, 0, {1, 1, 1}, 1});
    GBuffer gb = render(s, 120, 120);
    // One width all round: lines weighed by the light reach further into
    // the limb on its dark side, where the turning normals give faint
    // crease values in both modes.
    std::vector<float> aa = outline_mask(gb, {{"outline.light_weight", "0"}});
    std::vector<float> hard = outline_mask(
        gb, {{"outline.antialias", "false"}, {"outline.light_weight", "0"}});
    size_t partial = 0, hard_partial = 0;
    for (size_t i = 0; i < aa.size(); ++i) {
        partial += aa[i] > 0.05f && aa[i] < 0.95f;
        hard_partial += hard[i] > 0.05f && hard[i] < 0.95f;
    }
    // Hard lines are whole pixels: partial alpha only where a gap falls
    // inside the thresholds' smoothstep, a few pixels against the hundred
    // and more of the antialiased edge.
    EXPECT_GT(partial, 50u);
    EXPECT_LT(hard_partial * 10, partial);
}

TEST(Outline, SquareKernelIsThePapersShape)
{
    GBuffer gb = render(sphere_scene(1.0f), 80, 60);
    std::vector<float> sq = outline_mask(gb, {{"outline.kernel", "square"}});
    std::vector<float> ci = outline_mask(gb, {{"outline.kernel", "circle"}});
    // The square holds the circle: its lines are at least as heavy at
    // every pixel, and heavier in all (the corners reach further along
    // the sphere's diagonal edges).
    double square_ink = 0, circle_ink = 0;
    for (size_t i = 0; i < sq.size(); ++i) {
        ASSERT_GE(sq[i], ci[i] - 1e-6f) << "pixel " << i;
        square_ink += sq[i];
        circle_ink += ci[i];
    }
    EXPECT_GT(circle_ink, 50.0);
    EXPECT_GT(square_ink, 1.05 * circle_ink);
}

TEST(Outline, DistortionZeroIsNoNoise)
{
    GBuffer gb = render(sphere_scene(1.0f), 80, 60);
    std::vector<float> base = outline_mask(gb);
    EXPECT_EQ(base, outline_mask(gb, {{"outline.distortion", "0"},
                                      {"outline.seed", "99"}}));
    EXPECT_EQ(base, outline_mask(gb, {{"outline.distortion", "0"},
                                      {"outline.distortion_space", "screen"}}));
    EXPECT_NE(base, outline_mask(gb, {{"outline.distortion", "3"}}));
}

TEST(Outline, SeedChangesTheWobbleAndIsRepeatable)
{
    GBuffer gb = render(sphere_scene(1.0f), 80, 60);
    Settings a = {{"outline.distortion", "3"},
                  {"outline.distortion_space", "screen"},
                  {"outline.distortion_scale", "8"},
                  {"outline.seed", "1"}};
    Settings b = a;
    b[3].second = "2";
    EXPECT_EQ(outline_mask(gb, a), outline_mask(gb, a));
    EXPECT_NE(outline_mask(gb, a), outline_mask(gb, b));
}

TEST(Outline, BoilReseedsByFrameOnly)
{
    GBuffer gb = render(sphere_scene(1.0f), 80, 60);
    Settings s = {{"outline.distortion", "3"}, {"outline.boil", "2"}};
    gb.frame_number = 4;
    std::vector<float> f4 = outline_mask(gb, s);
    gb.frame_number = 5;
    EXPECT_EQ(f4, outline_mask(gb, s)); // same block of 2 frames
    gb.frame_number = 6;
    EXPECT_NE(f4, outline_mask(gb, s));
    s[1].second = "0"; // stable: every frame the same
    gb.frame_number = 4;
    std::vector<float> stable = outline_mask(gb, s);
    gb.frame_number = 6;
    EXPECT_EQ(stable, outline_mask(gb, s));
}

TEST(Outline, SurfaceNoiseFollowsTheSurface)
{
    GBuffer gb = render(sphere_scene(1.0f), 100, 60);
    const int dx = 9;
    GBuffer moved = shifted(gb, dx);
    for (const char* space : {"surface", "screen"}) {
        Settings s = {{"outline.distortion", "3"},
                      {"outline.distortion_space", space},
                      {"outline.distortion_scale", "6"}};
        std::vector<float> a = outline_mask(gb, s), b = outline_mask(moved, s);
        size_t differ = 0;
        for (int y = 0; y < 60; ++y)
            for (int x = 0; x + dx < 100; ++x)
                differ += a[size_t(y * 100 + x)] != b[size_t(y * 100 + x + dx)];
        if (std::string(space) == "surface")
            EXPECT_EQ(differ, 0u) << "surface noise must move with the surface";
        else
            EXPECT_GT(differ, 0u) << "screen noise stays put (swims)";
    }
}

TEST(Outline, SameLinesAtAnyColumnOffset)
{
    // The pass works four pixels at a time over tiles of 256 columns: a
    // surface moved by 1..3 pixels lands on other lanes and tile edges, and
    // a 601-wide frame ends in a partial group. The lines must move with it
    // bit for bit. (In scene units: with relative ones, the part of the
    // sphere pushed out of the frame would move the median depth.)
    const int width = 601, height = 70;
    GBuffer gb = render(sphere_scene(1.0f), width, height);
    for (const Settings& s : {Settings{{"outline.units", "scene"}},
                              Settings{{"outline.units", "scene"},
                                       {"outline.antialias", "false"},
                                       {"outline.kernel", "square"}},
                              Settings{{"outline.units", "scene"},
                                       {"outline.side", "both"},
                                       {"outline.metric", "distance"}}})
        for (int dx : {1, 2, 3, 256}) {
            GBuffer moved = shifted(gb, dx);
            std::vector<float> a = outline_mask(gb, s),
                               b = outline_mask(moved, s);
            size_t differ = 0, lines = 0;
            for (int y = 0; y < height; ++y)
                for (int x = 0; x + dx < width; ++x) {
                    differ += a[size_t(y * width + x)] !=
                              b[size_t(y * width + x + dx)];
                    lines += a[size_t(y * width + x)] > 0.5f;
                }
            EXPECT_EQ(differ, 0u) << "shifted by " << dx;
            EXPECT_GT(lines, 100u);
        }
}

TEST(Outline, PositionRebuiltFromDepthMatches)
{
    GBuffer gb = render(sphere_scene(1.0f), 100, 75);
    GBuffer depth_only(gb.data_window(), gb.display_window());
    for (Role r : {Role::Depth, Role::Normal, Role::Alpha, Role::ObjectId,
                   Role::DiffuseLight})
        depth_only.allocate(r).pixels = gb.plane(r).pixels;
    ParamSet params(all_param_defs());
    params.set("outline.fov", "40", "test");
    const Plan p({"outline"}, params);
    auto has = [&](Role r) { return depth_only.has(r); };
    const PassDeclaration d = p.declarations(has)[0];
    EXPECT_EQ(d.roles[0].role, Role::Depth);
    EXPECT_TRUE(d.roles[0].required);
    const Canvas frame = run_plan(p, depth_only, 0);
    std::vector<float> rebuilt(frame.mask_pixels(0).begin(),
                               frame.mask_pixels(0).end());
    std::vector<float> direct = outline_mask(gb, {{"outline.fov", "40"}});
    size_t differ = 0;
    for (size_t i = 0; i < direct.size(); ++i)
        differ += std::abs(direct[i] - rebuilt[i]) > 0.01f;
    EXPECT_LT(differ, direct.size() / 200);
}

TEST(Outline, DarkenModeUsesTheAlbedo)
{
    GBuffer gb = render(sphere_scene(1.0f), 80, 60);
    ParamSet params(all_param_defs());
    params.set("outline.ink_mode", "darken", "test");
    params.set("outline.darken", "0.5", "test");
    Canvas f = run_plan(Plan({"outline"}, params), gb, 0);
    // Find a fully inked pixel: its colour is half the albedo.
    for (int y = 0; y < 60; ++y)
        for (int x = 0; x < 80; ++x)
            if (*f.mask(0, x, y) == 1.0f) {
                EXPECT_NEAR(f.rgba(x, y)[0], 0.4f, 1e-5f);
                EXPECT_NEAR(f.rgba(x, y)[1], 0.1f, 1e-5f);
                return;
            }
    FAIL() << "no inked pixel";
}

TEST(Outline, ObjectIdsSeparateTouchingObjects)
{
    // Two boxes side by side at the same depth: no position edge between
    // them, only the ID boundary.
    Scene s;
    s.camera = {{0, 0, 5}, {0, 0, 0}, 40.0f};
    s.primitives.push_back(
        {Primitive::Box, {-1, -1, -0.5f}, {0, 1, 0.5f}, 0, 0, {1, 0, 0}, 1});
    s.primitives.push_back(
        {Primitive::Box, {0, -1, -0.5f}, {1, 1, 0.5f}, 0, 0, {0, 0, 1}, 2});
    GBuffer gb = render(s, 100, 80);
    auto line_at_seam = [&](const Settings& st) {
        std::vector<float> m = outline_mask(gb, st);
        return std::max(mask_at(gb, m, 49, 40), mask_at(gb, m, 50, 40));
    };
    EXPECT_GT(line_at_seam({}), 0.9f);
    EXPECT_LT(line_at_seam({{"outline.object_weight", "0"}}), 0.05f);
}

TEST(Outline, BlenderMasksMatchTheScalarReference)
{
    // The pass runs four pixels at a time over gathered tiles; its masks on
    // both Blender renders (normals decoded as half, as the CLI does) stay
    // within float rounding of the plain scalar outline in
    // tests/reference_outline.cpp, and differ from it nowhere by more.
    struct Case {
        const char* scene;
        Settings sets;
    };
    const Case cases[] = {
        {"shapes", {}},
        {"wide", {}},
        {"wide", {{"outline.distortion", "2"}}},
        {"wide",
         {{"outline.distortion", "3"}, {"outline.distortion_space", "screen"}}},
        {"wide",
         {{"outline.side", "both"},
          {"outline.metric", "distance"},
          {"outline.antialias", "false"}}},
        {"shapes",
         {{"outline.kernel", "square"},
          {"outline.radius", "3.5"},
          {"outline.material_weight", "1"},
          {"outline.despeckle", "false"}}},
    };
    for (const Case& c : cases) {
        GBufferFile file = GBufferFile::open(
            std::string(COMICPASS_TESTDATA "/blender/") + c.scene + ".exr");
        AovMapping mapping = file.map_aovs({});
        ParamSet params(all_param_defs());
        for (const auto& [k, v] : c.sets)
            params.set(k, v, "test");
        const Plan plan({"outline"}, params);
        const GBuffer gb = decode_for(plan, file, mapping);
        const Canvas frame = run_plan(plan, gb, 2);
        const std::vector<float> reference = reference_outline_mask(gb, params);
        ASSERT_EQ(reference.size(), frame.mask_pixels(0).size());
        float worst = 0;
        size_t inked = 0;
        for (size_t i = 0; i < reference.size(); ++i) {
            worst = std::max(worst,
                             std::abs(reference[i] - frame.mask_pixels(0)[i]));
            inked += reference[i] > 0.5f;
        }
        EXPECT_LE(worst, 1e-5f)
            << c.scene << " with " << c.sets.size() << " settings";
        EXPECT_GT(inked, reference.size() / 100)
            << c.scene << ": the reference draws nothing";
    }
}

TEST(Outline, PositionsRebuiltFromDepthMatchTheScalarReference)
{
    GBuffer gb = render(sphere_scene(1.0f), 90, 70);
    gb.plane(Role::Position) = RolePlane();
    ParamSet params(all_param_defs());
    params.set("outline.distortion", "1.5", "test");
    const Canvas frame = run_plan(Plan({"outline"}, params), gb, 1);
    const std::vector<float> reference = reference_outline_mask(gb, params);
    for (size_t i = 0; i < reference.size(); ++i)
        ASSERT_NEAR(reference[i], frame.mask_pixels(0)[i], 1e-5f)
            << "pixel " << i;
}

TEST(Outline, MissingNormalsAreReportedOnlyWhenTheyMatter)
{
    GBuffer gb = render(sphere_scene(), 40, 30);
    gb.plane(Role::Normal) = RolePlane();
    gb.source = "no_normals.exr";
    auto warnings_for = [&](const Settings& sets) {
        ParamSet params(all_param_defs());
        for (const auto& [k, v] : sets)
            params.set(k, v, "test");
        const Plan plan({"outline"}, params);
        const WarningList warnings;
        run_plan(plan, gb, 1, 16, &warnings);
        return warnings.messages();
    };
    const std::vector<std::string> lines = warnings_for({});
    ASSERT_EQ(lines.size(), 1u);
    EXPECT_NE(lines[0].find("no normal pass"), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find("no inner contours"), std::string::npos)
        << lines[0];
    // Creases and inner contours off and the paper's plain distance:
    // nothing is lost.
    EXPECT_TRUE(warnings_for({{"outline.normal_weight", "0"},
                              {"outline.contour_weight", "0"},
                              {"outline.metric", "distance"}})
                    .empty());
    // Inner contours alone are reported too.
    const std::vector<std::string> contours = warnings_for(
        {{"outline.normal_weight", "0"}, {"outline.metric", "distance"}});
    ASSERT_EQ(contours.size(), 1u);
    EXPECT_NE(contours[0].find("so the outline draws no inner contours "
                               "(outline.contour_weight); enable the normal "
                               "pass for it"),
              std::string::npos)
        << contours[0];
}

TEST(Outline, AnIdPassThatChangesEverywhereIsReported)
{
    GBuffer gb = render(sphere_scene(), 40, 30);
    gb.source = "noisy_ids.exr";
    const auto warnings_for = [&](GBuffer& frame) {
        ParamSet params(all_param_defs());
        const Plan plan({"outline"}, params);
        const WarningList warnings;
        run_plan(plan, frame, 1, 16, &warnings);
        return warnings.messages();
    };
    // The sphere's one object against the background: no warning.
    ASSERT_TRUE(gb.has(Role::ObjectId));
    EXPECT_TRUE(warnings_for(gb).empty());
    // A new ID every few pixels, as a filtered ID pass has.
    RolePlane& ids = gb.plane(Role::ObjectId);
    ids.source_channels = "ViewLayer.IndexOB.X";
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x)
            *gb.at(Role::ObjectId, x, y) = float((x / 3 + y) % 7);
    const std::vector<std::string> lines = warnings_for(gb);
    ASSERT_EQ(lines.size(), 1u);
    EXPECT_NE(lines[0].find("object-ID edges alone would ink at least 95% of "
                            "the surfaces: the IDs of ViewLayer.IndexOB.X "
                            "change"),
              std::string::npos)
        << lines[0];
    // Unknown IDs (NaN, between two indices) draw no ID edge, and are
    // reported as what they are.
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x)
            *gb.at(Role::ObjectId, x, y) =
                (x + y) % 2 ? std::numeric_limits<float>::quiet_NaN() : 1.0f;
    const std::vector<std::string> unknown = warnings_for(gb);
    ASSERT_EQ(unknown.size(), 1u);
    EXPECT_NE(unknown[0].find("of the surface pixels of ViewLayer.IndexOB.X "
                              "lie between two indices"),
              std::string::npos)
        << unknown[0];
    EXPECT_EQ(unknown[0].find("would ink"), std::string::npos);
}

namespace {

// Looks that draw creases, and looks that draw none.
const std::vector<Settings> crease_looks = {
    {},
    {{"outline.depth_adaptive", "false"}, {"outline.radius", "3"}},
    {{"outline.side", "both"}, {"outline.material_weight", "1"}},
};
const std::vector<Settings> crease_free_looks = {
    {{"outline.normal_weight", "0"}},
    {{"outline.normal_weight", "0"}, {"outline.metric", "distance"}},
    {{"outline.units", "scene"}, {"outline.normal_weight", "0"}},
};

// The outline pass's mask on `gb` against the scalar reference, under
// each look: no pixel differs by more than float rounding, and the
// reference inks something.
void expect_outline_matches_reference(const GBuffer& gb, const char* what,
                                      const std::vector<Settings>& looks)
{
    for (const Settings& sets : looks) {
        ParamSet params(all_param_defs());
        for (const auto& [k, v] : sets)
            params.set(k, v, "test");
        const std::vector<float> mask = outline_mask(gb, sets, 2);
        const std::vector<float> reference = reference_outline_mask(gb, params);
        ASSERT_EQ(reference.size(), mask.size());
        size_t inked = 0, differing = 0;
        for (size_t i = 0; i < reference.size(); ++i) {
            inked += reference[i] > 0.0f;
            differing += std::abs(reference[i] - mask[i]) > 1e-5f;
        }
        EXPECT_EQ(differing, 0u) << what << ", " << sets.size() << " settings";
        EXPECT_GT(inked, reference.size() / 400)
            << what << ", " << sets.size() << " settings";
    }
}

Primitive ground()
{
    return {Primitive::Plane,   {0, 0, 0}, {0, 1, 0}, 0, 0,
            {0.7f, 0.7f, 0.7f}, 1};
}

// A slope meeting the ground along z = -5 in a 45 degree crease, between
// the angles where a crease line starts (35) and is opaque (60).
Primitive slope()
{
    return {Primitive::Plane,
            {0, 0, -5},
            glm::normalize(glm::vec3(0, 1, 1)),
            0,
            0,
            {0.7f, 0.7f, 0.7f},
            1};
}

} // namespace

TEST(Outline, QuietWindowsSkipOnlyWhatCannotInk)
{
    // The pass reads no taps for centres whose whole window provably inks
    // nothing (no background, no ID boundary, no crease, every difference
    // below the line's start). Frames made to defeat that proof still
    // match the scalar reference: steps between parallel planes just below
    // and above the threshold (the plane offsets differ, the normals do
    // not), normals scaled to half and to 2.5 times unit length,
    // non-finite positions and normals, and a shallow crease seen close
    // up (where the windows' positions differ little).
    Scene s;
    s.camera = {{0, 3, 8}, {0, 0, 0}, 50.0f};
    s.primitives.push_back(ground());
    const float heights[] = {0.02f, 0.06f, 0.12f, 0.3f};
    for (int i = 0; i < 4; ++i)
        s.primitives.push_back({Primitive::Box,
                                {-4.0f + 2.0f * float(i), 0, -1},
                                {-2.8f + 2.0f * float(i), heights[i], 0.5f},
                                0,
                                0,
                                {0.7f, 0.7f, 0.7f},
                                1});
    s.primitives.push_back(
        {Primitive::Sphere, {0, 1, -3}, {}, 1.0f, 0, {0.8f, 0.3f, 0.2f}, 2});
    s.primitives.push_back(slope());
    GBuffer gb = render(s, 320, 200);
    float* normals = gb.plane(Role::Normal).pixels.data();
    float* positions = gb.plane(Role::Position).pixels.data();
    for (int y = 0; y < gb.height(); ++y)
        for (int x = 0; x < gb.width(); ++x) {
            const size_t i = 3 * (size_t(y) * size_t(gb.width()) + size_t(x));
            const float scale = x < 100 ? 0.5f : x > 150 ? 2.5f : 1.0f;
            for (int c = 0; c < 3; ++c)
                normals[i + size_t(c)] *= scale;
        }
    positions[3 * (120 * 320 + 40)] = std::nanf("");
    normals[3 * (130 * 320 + 200) + 1] = INFINITY;
    expect_outline_matches_reference(gb, "steps", crease_looks);
    expect_outline_matches_reference(gb, "steps", crease_free_looks);
    // The steps between parallel planes are lines in the reference, where
    // no normal differs: the plane offsets alone must stop the skip.
    const std::vector<float> mask =
        outline_mask(gb, {{"outline.normal_weight", "0"}}, 1);
    float step_line = 0;
    for (int y = 70; y < 150; ++y)
        for (int x = 0; x < gb.width(); ++x)
            step_line = std::max(step_line, mask_at(gb, mask, x, y));
    EXPECT_GT(step_line, 0.5f);

    Scene close_up;
    close_up.camera = {{0, 2.5f, -1}, {0, 0, -5}, 5.0f};
    close_up.primitives = {ground(), slope()};
    expect_outline_matches_reference(render(close_up, 320, 200), "crease",
                                     crease_looks);
}

TEST(Outline, WideLinesNearTheCameraAreNotSkipped)
{
    // Most centres' taps stay within the width at the near depth, and the
    // pass proves quiet windows over that smaller reach; a centre nearer
    // than the near depth has wider lines, and its groups must be proved
    // over the whole reach. A small card close to the camera, in front of
    // boxes and ground far off, against the scalar reference, with wide
    // lines and thin ones.
    Scene s;
    s.camera = {{0, 3, 8}, {0, 0, 0}, 50.0f};
    s.primitives.push_back(ground());
    for (int i = 0; i < 3; ++i)
        s.primitives.push_back({Primitive::Box,
                                {-4.0f + 3.0f * float(i), 0, -2},
                                {-3.0f + 3.0f * float(i), 0.8f, -1},
                                0,
                                0,
                                {0.7f, 0.7f, 0.7f},
                                1});
    // A card a unit from the camera, facing it: its flat inside is where
    // the short windows prove quiet what the wide line inks.
    s.primitives.push_back({Primitive::Box,
                            {0.0f, 2.55f, 6.95f},
                            {0.1f, 2.63f, 7.0f},
                            0,
                            0,
                            {0.8f, 0.3f, 0.2f},
                            2});
    const GBuffer gb = render(s, 320, 200);
    expect_outline_matches_reference(
        gb, "near card",
        {{}, {{"outline.radius", "3"}}, {{"outline.light_weight", "0"}}});
}

TEST(Outline, InnerContoursAreNotSkipped)
{
    // Over a curved surface a group's window spans a wide range of n . v,
    // so inner contours are ruled out per centre: no tap faces the camera
    // more than it by contour_jump_lo, or no step reaches contour_gap_lo
    // of where its line starts. Spheres of one object, each partly in
    // front of the next, with lines wide enough that a window covers much
    // of a sphere, against the scalar reference.
    Scene spheres;
    spheres.camera = {{0, 1, 6}, {0, 1, 0}, 40.0f};
    spheres.primitives = {
        {Primitive::Sphere, {0, 1, 0}, {}, 1.0f, 0, {0.8f, 0.3f, 0.2f}, 1},
        {Primitive::Sphere,
         {0.9f, 0.7f, 0.75f},
         {},
         0.55f,
         0,
         {0.8f, 0.3f, 0.2f},
         1},
        {Primitive::Sphere,
         {-0.7f, 1.5f, 0.6f},
         {},
         0.45f,
         0,
         {0.8f, 0.3f, 0.2f},
         1}};
    expect_outline_matches_reference(
        render(spheres, 320, 200), "spheres",
        {{},
         {{"outline.radius", "6"}},
         {{"outline.radius", "6"}, {"outline.normal_weight", "0"}},
         {{"outline.radius", "6"}, {"outline.metric", "distance"}}});

    // A box 0.4 in front of a wall of the same object, seen from the side,
    // with lines that start only at steps of a unit: around the box's
    // side face (n . v 0.4 against the wall's 0.85) every step is below
    // where a line starts, and the contour is drawn from the steps alone.
    Scene box;
    box.camera = {{3, 1.5f, 6}, {0, 0, -0.5f}, 40.0f};
    box.primitives = {
        ground(),
        {Primitive::Plane, {0, 0, -1}, {0, 0, 1}, 0, 0, {0.7f, 0.7f, 0.7f}, 1},
        {Primitive::Box,
         {-0.5f, -0.5f, -0.6f},
         {0.5f, 0.5f, 0},
         0,
         0,
         {0.7f, 0.7f, 0.7f},
         1}};
    const GBuffer gb = render(box, 320, 200);
    const Settings steps = {{"outline.units", "scene"},
                            {"outline.min_distance", "1"},
                            {"outline.max_distance", "3"},
                            {"outline.depth_adaptive", "false"},
                            {"outline.normal_weight", "0"}};
    Settings plain_distance = steps;
    plain_distance.push_back({"outline.metric", "distance"});
    expect_outline_matches_reference(gb, "box before a wall",
                                     {steps, plain_distance});
    Settings no_contours = steps;
    no_contours.push_back({"outline.contour_weight", "0"});
    const std::vector<float> with = outline_mask(gb, steps, 1);
    const std::vector<float> without = outline_mask(gb, no_contours, 1);
    size_t contour_pixels = 0;
    for (size_t i = 0; i < with.size(); ++i)
        contour_pixels += with[i] > without[i] + 0.25f;
    EXPECT_GT(contour_pixels, 30u);
}

// outline.light_weight: a sphere lit from its right. The line's width on
// the dark (left) side against the lit (right) side, along the centre row:
// the mask summed from each silhouette inwards.
TEST(Outline, LightWeightThickensTheShadowSide)
{
    Scene scene = sphere_scene(1.0f);
    scene.light_dir = glm::normalize(glm::vec3(1.0f, 0.0f, 0.25f));
    const int w = 160, h = 120;
    GBuffer gb = render(scene, w, h);
    const int y = h / 2;
    auto widths = [&](const std::vector<float>& m) {
        float left = 0, right = 0;
        for (int x = 0; x < w / 2; ++x) {
            left += mask_at(gb, m, x, y);
            right += mask_at(gb, m, w - 1 - x, y);
        }
        return std::pair(left, right);
    };
    const auto [plain_left, plain_right] =
        widths(outline_mask(gb, {{"outline.light_weight", "0"}}));
    EXPECT_NEAR(plain_left, plain_right, 0.05f * plain_right);

    const auto [dark, lit] =
        widths(outline_mask(gb, {{"outline.light_weight", "1"}}));
    std::printf("light weight 1: dark side %.2f px, lit side %.2f px "
                "(%.2fx); one width: %.2f and %.2f px\n",
                dark, lit, dark / lit, plain_left, plain_right);
    EXPECT_GE(dark, 1.6f * lit) << dark << " vs " << lit;
    EXPECT_GT(dark, plain_left);
    EXPECT_LT(lit, plain_right);
    // Half the effect lies between none and all of it.
    const auto [half_dark, half_lit] =
        widths(outline_mask(gb, {{"outline.light_weight", "0.5"}}));
    EXPECT_GT(half_dark, plain_left);
    EXPECT_LT(half_dark, dark);
    EXPECT_LT(half_lit, plain_right);
    EXPECT_GT(half_lit, lit);
}
