// comicpass tests: outline quality against Blender's Freestyle lines, which
// are drawn from the mesh itself (silhouettes, borders, creases; thickness
// 1). Recall: Freestyle pixels with an outline pixel within 4 px.
// Precision: outline pixels within 4 px of a Freestyle pixel.
#include <cstdio>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/plan.h>

#include "gbuffer/gbuffer_file.h"

#include "freestyle_lines.h"
#include "synthetic.h"

using namespace comicpass;

namespace {

constexpr float outline_on = 0.5f; // mask > 0.5 counts as a line pixel

using Settings = std::vector<std::pair<std::string, std::string>>;

using testkit::freestyle_and_contact_lines;
using testkit::freestyle_lines;
using testkit::Lines;

/// The outline pass's lines on the frame in `path`.
Lines outline_lines(const std::string& path, const Settings& sets = {})
{
    GBufferFile file = GBufferFile::open(path);
    AovMapping mapping = file.map_aovs({});
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "test");
    const Plan plan({"outline"}, params);
    GBuffer gb = testkit::decode_for(plan, file, mapping);
    Canvas frame = testkit::run_plan(plan, gb, 0);
    Lines lines{{}, gb.width(), gb.height()};
    lines.on.resize(size_t(lines.width * lines.height));
    for (size_t i = 0; i < lines.on.size(); ++i)
        lines.on[i] = frame.mask_pixels(0)[i] > outline_on;
    return lines;
}

testkit::LineScore score(const Lines& lines, const Lines& truth,
                         const std::string& what, int tolerance = 4)
{
    EXPECT_EQ(lines.width, truth.width);
    EXPECT_EQ(lines.height, truth.height);
    testkit::LineScore s = testkit::score_lines(lines.on, truth.on, lines.width,
                                                lines.height, tolerance);
    std::printf("%s: precision %.4f recall %.4f at %d px (lines %zu px, "
                "truth %zu px)\n",
                what.c_str(), s.precision, s.recall, tolerance, s.line_pixels,
                s.truth_pixels);
    return s;
}

testkit::LineScore score_scene(const std::string& path,
                               const Settings& sets = {})
{
    return score(outline_lines(path, sets), freestyle_lines(path), path);
}

} // namespace

TEST(OutlineQuality, ShapesSceneAgainstFreestyle)
{
    testkit::LineScore s =
        score_scene(COMICPASS_TESTDATA "/blender/shapes.exr");
    EXPECT_GE(s.recall, 0.97);
    EXPECT_GE(s.precision, 0.95);
}

TEST(OutlineQuality, WideSceneAgainstFreestyle)
{
    testkit::LineScore s = score_scene(COMICPASS_TESTDATA "/blender/wide.exr");
    EXPECT_GE(s.recall, 0.97);
    EXPECT_GE(s.precision, 0.95);
}

// The scenes of the kinds that matter for comics, each scored against its
// Freestyle lines and contact lines at 4 px and at 2 px with the default
// look.
struct SceneTarget {
    const char* scene;
    double precision4, recall4, precision2, recall2;
};

class ComicScenes : public ::testing::TestWithParam<SceneTarget> {};

TEST_P(ComicScenes, AgainstFreestyle)
{
    const SceneTarget& t = GetParam();
    const std::string path =
        std::string(COMICPASS_TESTDATA "/blender/") + t.scene + ".exr";
    const Lines lines = outline_lines(path),
                truth = freestyle_and_contact_lines(path);
    const testkit::LineScore at4 = score(lines, truth, path + " 4 px", 4);
    const testkit::LineScore at2 = score(lines, truth, path + " 2 px", 2);
    score(lines, truth, path + " 1 px", 1); // for the README's table
    EXPECT_GE(at4.precision, t.precision4);
    EXPECT_GE(at4.recall, t.recall4);
    EXPECT_GE(at2.precision, t.precision2);
    EXPECT_GE(at2.recall, t.recall2);
}

INSTANTIATE_TEST_SUITE_P(
    OutlineQuality, ComicScenes,
    ::testing::Values(SceneTarget{"head", 0.97, 0.97, 0.95, 0.95},
                      SceneTarget{"interior", 0.97, 0.97, 0.95, 0.95},
                      SceneTarget{"railing", 0.97, 0.97, 0.95, 0.95},
                      SceneTarget{"crowd", 0.97, 0.97, 0.95, 0.95},
                      SceneTarget{"monkey", 0.97, 0.97, 0.95, 0.95},
                      SceneTarget{"figure", 0.97, 0.97, 0.95, 0.95}),
    [](const ::testing::TestParamInfo<SceneTarget>& info) {
        return std::string(info.param.scene);
    });

TEST(OutlineQuality, SameLinesInCentimetres)
{
    // The shapes scene built 100 times larger (a scene in centimetres, as
    // Maya and Houdini scenes are), rendered with the same camera: the
    // same picture, so the same lines at the defaults. Both are scored
    // against the metre frame's Freestyle lines, which are the picture's
    // (Freestyle's own view map drops a few lines of the scaled scene).
    const std::string metres = COMICPASS_TESTDATA "/blender/shapes.exr",
                      centimetres = COMICPASS_TESTDATA "/blender/shapes_cm.exr";
    const Lines m = outline_lines(metres), cm = outline_lines(centimetres);
    const testkit::LineScore agree = score(cm, m, "centimetres vs metres", 1);
    EXPECT_GE(agree.precision, 0.99);
    EXPECT_GE(agree.recall, 0.99);
    const Lines truth = freestyle_lines(metres);
    for (const Lines* lines : {&m, &cm}) {
        const testkit::LineScore s = score(*lines, truth, "against Freestyle");
        EXPECT_GE(s.recall, 0.97);
        EXPECT_GE(s.precision, 0.95);
    }
    // In scene units the metre-sized depths are wrong in centimetres, the
    // failure the relative units exist for: every surface is beyond
    // outline.far (100), so every line has the far width, and the lines
    // have well under the ink of the picture's (relative units: 3292 px,
    // scene: 2116 px; both with one width, not weighed by the light).
    const Lines one_width =
        outline_lines(centimetres, {{"outline.light_weight", "0"}});
    const Lines scene =
        outline_lines(centimetres, {{"outline.units", "scene"},
                                    {"outline.light_weight", "0"}});
    const testkit::LineScore thin =
        score(scene, truth, "centimetres, units=scene");
    EXPECT_LT(double(thin.line_pixels),
              0.75 * double(score(one_width, truth, "one width").line_pixels));
}

TEST(OutlineQuality, SilhouetteOnAFilteredEdge)
{
    // OpenEXR's beach ball: all half, its depth filtered at the edge and
    // its alpha ramping over ~40 px of motion blur, with Z = 0 where it is
    // empty. The silhouette belongs where the ball covers half the pixel,
    // not at the faint outer end of the blur where the depth first says
    // "surface".
    const std::string path =
        COMICPASS_TESTDATA "/external/Beachball_singlepart.0001.exr";
    GBufferFile file = GBufferFile::open(path);
    AovMapping mapping = file.map_aovs({});
    const Plan plan({"outline"}, ParamSet(all_param_defs()));
    GBuffer gb = testkit::decode_for(plan, file, mapping);
    ASSERT_TRUE(gb.has(Role::Alpha));
    Canvas frame = testkit::run_plan(plan, gb, 0);
    const Region dw = gb.data_window();
    const int w = dw.width();
    auto alpha = [&](int x, int y) { return *gb.at(Role::Alpha, x, y); };
    auto line = [&](int x, int y) {
        return frame.mask_pixels(
            0)[size_t(y - dw.ybegin) * size_t(w) + size_t(x - dw.xbegin)];
    };
    size_t edge = 0, inked = 0;
    for (int y = dw.ybegin + 1; y < dw.yend - 1; ++y)
        for (int x = dw.xbegin + 1; x < dw.xend - 1; ++x) {
            if (alpha(x, y) < 0.5f)
                continue;
            if (std::min({alpha(x - 1, y), alpha(x + 1, y), alpha(x, y - 1),
                          alpha(x, y + 1)}) >= 0.5f)
                continue;
            ++edge;
            inked += line(x, y) > 0.5f;
        }
    std::printf("%s: %zu of %zu alpha-edge pixels inked\n", path.c_str(), inked,
                edge);
    ASSERT_GT(edge, 1000u);
    EXPECT_GE(double(inked) / double(edge), 0.8);
}
