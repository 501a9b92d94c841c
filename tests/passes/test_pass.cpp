// comicpass tests: the Pass contract's paint target, how a pass's layer is
// laid over the frame.
#include <stdexcept>

#include <gtest/gtest.h>

#include "passes/pass.h"

using namespace comicpass;

TEST(PaintTarget, OnlyAPassThatDeclaredItReadsTheFrameBelow)
{
    const Region window(0, 2, 0, 1);
    Canvas frame(window, window, {"example"});
    frame.rgba(1, 0)[0] = 0.25f;
    PassDeclaration declared;
    declared.blend = Blend::Recolour;
    EXPECT_THROW(PaintTarget(frame, 0, declared).below(1, 0), std::logic_error);
    declared.reads_frame = true;
    const PaintTarget target(frame, 0, declared);
    EXPECT_EQ(target.below(1, 0)[0], 0.25f);
    // Recolour keeps the alpha and records the coverage as the mask.
    frame.rgba(1, 0)[3] = 0.5f;
    target.paint_with([](const auto& painter) {
        painter.paint(1, 0, glm::vec3(1, 2, 3), 0.75f);
    });
    EXPECT_EQ(frame.rgba(1, 0)[2], 3.0f);
    EXPECT_EQ(frame.rgba(1, 0)[3], 0.5f);
    EXPECT_EQ(*frame.mask(0, 1, 0), 0.75f);
}
