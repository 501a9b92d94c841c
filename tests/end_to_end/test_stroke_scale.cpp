// comicpass tests: strokes at a production frame's scale, on the held-out
// scenes Blender renders at 640x360 for the resolution tests
// (tests/blender/render_resolution_frames.sh): chains, not fragments.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include <comicpass/plan.h>

#include "strokes_testkit.h"

using namespace comicpass;

namespace {

struct ChainTarget {
    const char* scene;
    double ink_per_stroke; ///< px, at least
};

class StrokeScale : public ::testing::TestWithParam<ChainTarget> {};

} // namespace

TEST_P(StrokeScale, ChainsNotFragments)
{
    const ChainTarget& t = GetParam();
    const std::string path =
        std::string(COMICPASS_RESOLUTION_FRAMES "/") + t.scene + "_640.exr";
    const std::vector<Stroke> strokes = testkit::strokes_of(path);
    ASSERT_FALSE(strokes.empty()) << path;
    const StrokeParams params =
        stroke_table().resolve(ParamSet(all_param_defs()));
    double ink = 0;
    for (const Stroke& s : strokes)
        ink += testkit::ink_area(s, params);
    const double per_stroke = ink / double(strokes.size());
    std::printf("%s: %zu strokes, %.1f px of ink each\n", path.c_str(),
                strokes.size(), per_stroke);
    EXPECT_GE(per_stroke, t.ink_per_stroke);
}

// (The interior's bookshelf holds a hundred books a few pixels wide, each
// an object whose lines meet its neighbours' at junctions: its strokes
// are the shortest.)
INSTANTIATE_TEST_SUITE_P(Strokes, StrokeScale,
                         ::testing::Values(ChainTarget{"crowd", 20.0},
                                           ChainTarget{"railing", 20.0},
                                           ChainTarget{"interior", 20.0}),
                         [](const ::testing::TestParamInfo<ChainTarget>& info) {
                             return std::string(info.param.scene);
                         });
