// comicpass tests: shade.style=strokes, hatching from tonal art maps.
#include <algorithm>
#include <cstdio>
#include <fstream>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/error.h>
#include <comicpass/plan.h>

#include "passes/common/tonal_art_map.h"

#include "shading_testkit.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(Strokes, BundledMapNestsPixelForPixel)
{
    // Every stroke of a tone is in every darker tone: no texel has less
    // ink than it had a tone before, and each tone adds ink.
    const TonalArtMap& map = TonalArtMap::bundled();
    ASSERT_EQ(map.tones(), 8);
    ASSERT_EQ(map.size(), 256);
    for (int t = 1; t < map.tones(); ++t) {
        for (int y = 0; y < map.size(); ++y)
            for (int x = 0; x < map.size(); ++x)
                ASSERT_GE(map.texel(t, x, y), map.texel(t - 1, x, y))
                    << "tone " << t << " texel " << x << "," << y;
        EXPECT_GT(map.mean(t), map.mean(t - 1) + 0.05f) << t;
    }
    EXPECT_NEAR(map.mean(0), 0.06f, 0.01f);
    EXPECT_NEAR(map.mean(7), 0.76f, 0.01f);
    // Made again from its seed, the same map; another seed, other strokes.
    const TonalArtMap again = make_tonal_art_map(1),
                      other = make_tonal_art_map(2);
    int differ = 0;
    for (int y = 0; y < map.size(); ++y)
        for (int x = 0; x < map.size(); ++x) {
            ASSERT_EQ(again.texel(7, x, y), map.texel(7, x, y));
            differ += other.texel(7, x, y) != map.texel(7, x, y);
        }
    EXPECT_GT(differ, map.size() * map.size() / 4);
}

TEST(Strokes, InkRisesAsTheLightFallsOverTenDeciles)
{
    // Ten columns of light from just under the threshold (0.35) to almost
    // none: the strokes' mean ink rises from each to the next.
    const int w = 400, h = 256;
    GBuffer gb = card(w, h, 96, [&](int x, int) {
        return 0.35f * (1.0f - (float(x / 40) + 0.5f) / 10.0f);
    });
    for (const char* space : {"object", "uv", "screen"}) {
        Canvas f = run(gb, {"flat", "shade"},
                       {{"shade.style", "strokes"}, {"shade.space", space}});
        const int m = mask_index(f, "shade");
        double previous = 0.0;
        for (int decile = 0; decile < 10; ++decile) {
            const double ink =
                mean_mask(f, m, decile * 40, decile * 40 + 40, 0, h);
            EXPECT_GT(ink, previous) << space << " decile " << decile;
            previous = ink;
        }
        EXPECT_GT(previous, 0.6) << space; // the darkest: dense crosshatch
    }
}

TEST(Strokes, LitSurfacesGetNoStrokes)
{
    GBuffer gb = card(64, 64, 64, [](int, int) { return 0.5f; });
    Canvas f = run(gb, {"flat", "shade"}, {{"shade.style", "strokes"}});
    for (float v : f.mask_pixels(mask_index(f, "shade")))
        ASSERT_EQ(v, 0.0f);
    // The same card in shadow gets strokes: the pass draws.
    GBuffer dark = card(64, 64, 64, [](int, int) { return 0.1f; });
    Canvas g = run(dark, {"flat", "shade"}, {{"shade.style", "strokes"}});
    const PixelVector& ink = g.mask_pixels(mask_index(g, "shade"));
    EXPECT_GT(
        std::count_if(ink.begin(), ink.end(), [](float v) { return v > 0.5f; }),
        64 * 64 / 20);
}

TEST(Strokes, AUsersMapRoundTripsThroughItsPng)
{
    const std::string path = temp_path("strokes_roundtrip.png");
    TonalArtMap::bundled().save_png(path);
    const TonalArtMap loaded = TonalArtMap::load(path);
    ASSERT_EQ(loaded.tones(), 8);
    ASSERT_EQ(loaded.size(), 256);
    for (int t = 0; t < 8; ++t)
        for (int y = 0; y < 256; y += 7)
            for (int x = 0; x < 256; x += 5)
                ASSERT_NEAR(loaded.texel(t, x, y),
                            TonalArtMap::bundled().texel(t, x, y),
                            0.5f / 255.0f);
    // And a frame hatched with it is the bundled map's, to the file's
    // 8 bits.
    GBuffer gb = card(96, 96, 96, [](int x, int) { return 0.004f * float(x); });
    const Canvas bundled =
        run(gb, {"flat", "shade"}, {{"shade.style", "strokes"}});
    const Canvas own =
        run(gb, {"flat", "shade"},
            {{"shade.style", "strokes"}, {"shade.strokes", path}});
    const int m = mask_index(own, "shade");
    for (size_t i = 0; i < own.mask_pixels(m).size(); ++i)
        ASSERT_NEAR(own.mask_pixels(m)[i], bundled.mask_pixels(m)[i], 0.01f);
}

TEST(Strokes, BadMapsAreRefusedWithTheReason)
{
    // Not a PNG.
    const std::string text = temp_path("strokes_not_png.png");
    std::ofstream(text) << "not an image";
    std::string e = error_of([&] { TonalArtMap::load(text); });
    EXPECT_NE(e.find(text), std::string::npos) << e;
    EXPECT_NE(e.find("expected a PNG"), std::string::npos) << e;
    // Missing.
    e = error_of([&] { TonalArtMap::load(temp_path("no_such_strokes.png")); });
    EXPECT_NE(e.find("no_such_strokes.png"), std::string::npos) << e;
    // Not a strip of square tiles.
    const TonalArtMap& map = TonalArtMap::bundled();
    std::vector<float> tones;
    for (int t = 0; t < 3; ++t)
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x)
                tones.push_back(map.texel(2 * t, x, y));
    const std::string strip = temp_path("strokes_three.png");
    TonalArtMap(3, 32, tones, "test").save_png(strip);
    EXPECT_EQ(TonalArtMap::load(strip).tones(), 3);
    // A strip whose width is no whole number of square tiles, refused by
    // its shape before a pixel is read.
    const std::string odd_strip = temp_path("strokes_odd.png");
    {
        OIIO::ImageBuf img(OIIO::ImageSpec(100, 32, 1, OIIO::TypeUInt8));
        ASSERT_TRUE(img.write(odd_strip));
    }
    e = error_of([&] { TonalArtMap::load(odd_strip); });
    EXPECT_NE(e.find("100x32 pixels; expected a strip of 2 to 16 square "
                     "tone tiles"),
              std::string::npos)
        << e;
    // Tiles that are not a power of two.
    e = error_of(
        [&] { TonalArtMap(3, 24, std::vector<float>(3 * 24 * 24), "odd"); });
    EXPECT_NE(e.find("expected a power of two"), std::string::npos) << e;
    // A darker tone missing a lighter one's stroke, with the texel named.
    std::vector<float> broken = tones;
    broken[size_t(2 * 32 * 32 + 5 * 32 + 9)] = 0.0f; // tone 3, texel (9, 5)
    broken[size_t(1 * 32 * 32 + 5 * 32 + 9)] = 1.0f; // inked in tone 2
    e = error_of([&] { TonalArtMap(3, 32, broken, "broken.png"); });
    EXPECT_NE(e.find("broken.png: tone 3 has less ink than tone 2 at texel "
                     "(9, 5)"),
              std::string::npos)
        << e;
    // Through the parameter, the pass is refused before any frame.
    ParamSet params(all_param_defs());
    params.set("shade.style", "strokes", "test");
    params.set("shade.strokes", text, "test");
    e = error_of([&] { Plan({"flat", "shade"}, params); });
    EXPECT_NE(e.find(text), std::string::npos) << e;
}
