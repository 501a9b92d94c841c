// comicpass tests: outline quality against Blender's Freestyle lines, which
// are drawn from the mesh itself (silhouettes, borders, creases; thickness
// 1). Recall: Freestyle pixels with an outline pixel within 4 px.
// Precision: outline pixels within 4 px of a Freestyle pixel.
#include <cstdio>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/gbuffer_reader.h>
#include <comicpass/plan.h>

#include "synthetic.h"

using namespace comicpass;

namespace {

constexpr float outline_on = 0.5f; // mask > 0.5 counts as a line pixel
constexpr float freestyle_on =
    0.25f; // Freestyle's 1 px strokes are antialiased

testkit::LineScore
score_scene(const std::string& path,
            const std::vector<std::pair<std::string, std::string>>& sets = {})
{
    GBufferFile file = GBufferFile::open(path);
    AovMapping mapping = file.map_aovs({});
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "test");
    const Plan plan({"outline"}, params);
    GBuffer gb = testkit::decode_for(plan, file, mapping);
    Frame frame = testkit::run_plan(plan, gb, 0);

    OIIO::ImageBuf fs(path);
    int alpha = fs.spec().channelindex("ViewLayer.Freestyle.A");
    EXPECT_GE(alpha, 0) << path << " has no Freestyle pass";
    const int w = gb.width(), h = gb.height();
    std::vector<bool> line(size_t(w * h)), truth(size_t(w * h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = size_t(y * w + x);
            line[i] = frame.mask_pixels(0)[i] > outline_on;
            truth[i] = fs.getchannel(x, y, 0, alpha) > freestyle_on;
        }
    testkit::LineScore s = testkit::score_lines(line, truth, w, h, 4);
    std::printf(
        "%s: precision %.4f recall %.4f (outline %zu px, freestyle %zu px)\n",
        path.c_str(), s.precision, s.recall, s.line_pixels, s.truth_pixels);
    return s;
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
