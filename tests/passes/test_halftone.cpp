// comicpass tests: the halftone pass.
#include <cmath>

#include <gtest/gtest.h>

#include "shading_testkit.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(Halftone, CmykReproducesTone)
{
    for (float grey : {1.0f, 0.5f, 0.0f}) {
        GBuffer gb = card(160, 160, 160, [](int, int) { return 1.0f; });
        RolePlane& albedo = gb.plane(Role::Albedo);
        // Linear value whose sRGB encoding is `grey`.
        float lin = grey <= 0.04045f ? grey / 12.92f
                                     : std::pow((grey + 0.055f) / 1.055f, 2.4f);
        std::fill(albedo.pixels.begin(), albedo.pixels.end(), lin);
        Canvas f = run(gb, {"flat", "halftone"}, {});
        // Mean display value over the frame is the grey (K only, GCR 1).
        double sum = 0;
        for (int y = 0; y < 160; ++y)
            for (int x = 0; x < 160; ++x) {
                float v = f.rgba(x, y)[1];
                sum += v <= 0.0031308f
                           ? 12.92f * v
                           : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
            }
        EXPECT_NEAR(sum / (160 * 160), grey, 0.06) << grey;
    }
}
