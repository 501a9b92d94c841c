// comicpass tests: the dots pass.
#include <cmath>
#include <set>

#include <glm/gtc/type_ptr.hpp>

#include <gtest/gtest.h>

#include <comicpass/plan.h>

#include "gbuffer/camera.h"
#include "gbuffer/gbuffer_file.h"

#include "shading_testkit.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(Dots, ToneModeAreaTracksIntensity)
{
    // Specular ramp in 16 columns; target area = gain * (spec - threshold).
    GBuffer gb = card(
        512, 128, 128, [](int, int) { return 1.0f; },
        [](int x, int) { return 0.2f + float(x / 32) / 15.0f / 1.5f; });
    Frame f = run(gb, {"flat", "dots"},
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
    Frame f = run(gb, {"flat", "dots"}, s);
    int m = mask_index(f, "dots");
    // The cell spanning x = 50..59 has its centre lit (x = 55 is not, but
    // the centre pixel 54/55 decides for the whole cell): every pixel of
    // the cell's dot has the same state.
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
    }
    // The paper's behaviour (per-pixel light) would cut cell 5: check the
    // edge really runs through it.
    EXPECT_NE(spec(50, 0), spec(59, 0));
}

TEST(Dots, NoDotsInTheDark)
{
    GBuffer gb = card(
        64, 64, 64, [](int, int) { return 0.1f; },
        [](int, int) { return 1.0f; });
    Frame f = run(gb, {"flat", "dots"}, {});
    for (float v : f.mask_pixels(mask_index(f, "dots")))
        ASSERT_EQ(v, 0.0f);
}
