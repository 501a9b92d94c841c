// comicpass tests: finding the camera centre.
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

TEST(Camera, CentreRecoveredFromBlenderPositionPass)
{
    struct Case {
        const char* file;
        glm::vec3 camera; // from testdata/blender/render_gbuffers.py
    } cases[] = {{"shapes.exr", {0.0f, -8.5f, 4.0f}},
                 {"wide.exr", {0.0f, -5.0f, 5.0f}}};
    for (const Case& c : cases) {
        GBufferFile file = GBufferFile::open(
            std::string(COMICPASS_TESTDATA "/blender/") + c.file);
        GBuffer gb =
            decode(file, file.map_aovs({}), {Role::Position, Role::Depth});
        auto centre = find_camera_centre(WholeGBufferSurvey(gb));
        ASSERT_TRUE(centre) << c.file;
        EXPECT_EQ(centre->method, "fit to the position pass");
        // Scene size: the diagonal of the positions' bounding box.
        glm::vec3 lo(1e30f), hi(-1e30f);
        for (size_t i = 0; i < gb.pixel_count(); ++i) {
            if (gb.plane(Role::Depth).pixels[i] > 1e9f)
                continue;
            glm::vec3 p =
                glm::make_vec3(&gb.plane(Role::Position).pixels[3 * i]);
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        float size = glm::length(hi - lo);
        EXPECT_LT(glm::length(centre->position - c.camera), 0.01f * size)
            << c.file << ": found " << centre->position.x << ","
            << centre->position.y << "," << centre->position.z << " size "
            << size;
    }
}
