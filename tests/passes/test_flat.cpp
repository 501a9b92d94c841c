// comicpass tests: the flat pass, the comic frame's base colour and its
// coverage.
#include <gtest/gtest.h>

#include <comicpass/plan.h>

#include "passes/pass.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(FlatPass, AlbedoBaseCopiesAlbedoAndAlpha)
{
    GBuffer gb = render(sphere_scene(), 40, 30);
    Canvas f = run_passes(gb, {"flat"}, 0);
    int cx = 20, cy = 15;
    const float* c = f.rgba(cx, cy);
    const float* a = gb.at(Role::Albedo, cx, cy);
    EXPECT_FLOAT_EQ(c[0], a[0]);
    EXPECT_FLOAT_EQ(c[1], a[1]);
    EXPECT_FLOAT_EQ(c[2], a[2]);
    EXPECT_FLOAT_EQ(c[3], 1.0f);
    EXPECT_FLOAT_EQ(f.rgba(0, 0)[3], 0.0f); // background corner
    EXPECT_FLOAT_EQ(*f.mask(0, cx, cy), 1.0f);
}

TEST(FlatPass, BeautyBaseUsesBeauty)
{
    GBuffer gb = render(sphere_scene(), 40, 30);
    Canvas f = run_passes(gb, {"flat"}, 0, {{"flat.base", "beauty"}});
    EXPECT_FLOAT_EQ(f.rgba(20, 15)[0], gb.at(Role::Beauty, 20, 15)[0]);
    ParamSet params(all_param_defs());
    params.set("flat.base", "beauty", "test");
    const std::vector<PassDeclaration> d =
        Plan({"flat"}, params).declarations([](Role) { return true; });
    ASSERT_EQ(d.size(), 1u);
    EXPECT_EQ(d[0].roles[0].role, Role::Beauty);
    EXPECT_TRUE(d[0].roles[0].required);
    EXPECT_EQ(d[0].blend, Blend::Base);
}

TEST(FlatPass, AnOpaqueFilmsEmptyPixelsAreNoSurface)
{
    // Blender's default film: alpha 1 everywhere, the background's depth
    // far and its albedo black. Those pixels get no coverage (the paper
    // shows there); a surface pixel, and a far pixel with colour (a
    // resampled edge), keep theirs.
    GBuffer gb = render(sphere_scene(), 40, 30);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x)
            *gb.at(Role::Alpha, x, y) = 1.0f;
    gb.at(Role::Albedo, 1, 0)[0] = 0.5f; // far, but not black
    Canvas f = run_passes(gb, {"flat"}, 0);
    EXPECT_EQ(f.rgba(0, 0)[3], 0.0f);
    EXPECT_EQ(f.rgba(0, 0)[0], 0.0f);
    EXPECT_EQ(f.rgba(1, 0)[3], 1.0f);
    EXPECT_EQ(f.rgba(20, 15)[3], 1.0f);
    EXPECT_EQ(f.rgba(20, 15)[0], gb.at(Role::Albedo, 20, 15)[0]);
}
