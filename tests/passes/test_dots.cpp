// comicpass tests: the dots pass.
#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "shading_testkit.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(Dots, ToneModeAreaTracksIntensity)
{
    // Specular ramp in 16 columns; target area = gain * (spec - threshold).
    GBuffer gb = card(
        512, 128, 128, [](int, int) { return 1.0f; },
        [](int x, int) { return 0.2f + float(x / 32) / 15.0f / 1.5f; });
    Canvas f = run(gb, {"flat", "dots"},
                   {{"dots.space", "screen"}, {"dots.pitch", "8"}});
    int m = mask_index(f, "dots");
    double err = 0;
    for (int band = 0; band < 16; ++band) {
        float target = std::clamp(float(band) / 15.0f, 0.0f, 1.0f);
        err += std::abs(mean_mask(f, m, band * 32, band * 32 + 32, 0, 128) -
                        target);
    }
    EXPECT_LE(err / 16, 0.05);
}

TEST(Dots, DotsAreWholeOrAbsent)
{
    // A highlight with a hard edge through the middle of a row of cells:
    // the paper cuts dots at the edge; read at the cell centre they are
    // whole or absent.
    auto spec = [](int x, int) { return x < 53 ? 1.0f : 0.0f; };
    GBuffer gb = card(
        100, 40, 100, [](int, int) { return 1.0f; }, spec);
    Settings s = {{"dots.space", "screen"},
                  {"dots.pitch", "10"},
                  {"dots.mode", "fixed"},
                  {"dots.radius", "0.4"},
                  {"dots.antialias", "false"}};
    Canvas f = run(gb, {"flat", "dots"}, s);
    int m = mask_index(f, "dots");
    // The cell spanning x = 50..59 has its centre lit (x = 55 is not, but
    // the centre pixel 54/55 decides for the whole cell): every pixel of
    // the cell's dot has the same state.
    std::vector<float> state(10);
    for (int cell = 0; cell < 10; ++cell) {
        std::set<float> states;
        for (int y = 0; y < 40; ++y)
            for (int x = cell * 10; x < cell * 10 + 10; ++x) {
                float dx = (x + 0.5f) / 10.0f - (cell + 0.5f),
                      dy = (y + 0.5f) / 10.0f;
                dy -= std::floor(dy) + 0.5f;
                if (std::sqrt(dx * dx + dy * dy) < 0.35f)
                    states.insert(f.mask_pixels(m)[size_t(y * 100 + x)]);
            }
        EXPECT_EQ(states.size(), 1u) << "cell " << cell << " is cut";
        state[size_t(cell)] = states.empty() ? -1.0f : *states.begin();
    }
    // The lit cells have whole dots, the dark ones none, and the cell the
    // edge runs through (x = 50..59, which per-pixel light would cut) is
    // one or the other.
    for (int cell = 0; cell < 5; ++cell)
        EXPECT_EQ(state[size_t(cell)], 1.0f) << "lit cell " << cell;
    for (int cell = 6; cell < 10; ++cell)
        EXPECT_EQ(state[size_t(cell)], 0.0f) << "dark cell " << cell;
    EXPECT_TRUE(state[5] == 0.0f || state[5] == 1.0f) << state[5];
}

TEST(Dots, NoDotsInTheDark)
{
    GBuffer gb = card(
        64, 64, 64, [](int, int) { return 0.1f; },
        [](int, int) { return 1.0f; });
    Canvas f = run(gb, {"flat", "dots"}, {});
    for (float v : f.mask_pixels(mask_index(f, "dots")))
        ASSERT_EQ(v, 0.0f);
    // The same highlight on a lit card has its dots: the pass draws.
    GBuffer lit = card(
        64, 64, 64, [](int, int) { return 1.0f; },
        [](int, int) { return 1.0f; });
    Canvas g = run(lit, {"flat", "dots"}, {});
    const PixelVector& dots = g.mask_pixels(mask_index(g, "dots"));
    EXPECT_GT(std::count_if(dots.begin(), dots.end(),
                            [](float v) { return v > 0.5f; }),
              64 * 64 / 10);
}
