// comicpass tests: colour management.
#include <cmath>
#include <cstring>
#include <filesystem>

#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/error.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(Color, EmbeddedConfigDefaults)
{
    ColorManagement cm;
    EXPECT_EQ(cm.working_space(), "Linear Rec.709 (sRGB)");
    EXPECT_EQ(cm.param_space(), "sRGB - Texture");
    EXPECT_EQ(cm.display(), "sRGB - Display");
    EXPECT_EQ(cm.view(), "Standard");
    // sRGB 0.5 is linear 0.214; white stays white.
    glm::vec3 half = cm.param_to_working(glm::vec3(0.5f));
    EXPECT_NEAR(half.x, 0.21404f, 1e-4f);
    glm::vec3 white = cm.param_to_working(glm::vec3(1.0f));
    EXPECT_NEAR(white.y, 1.0f, 1e-4f);
}

namespace {

// Decode every role of `file` at full precision, converted by `color` as
// the CLI's decoder converts them.
GBuffer decode_converted(const GBufferFile& file, const ColorManagement& color)
{
    const AovMapping mapping = file.map_aovs({});
    std::vector<RoleRequest> roles;
    for (Role r : all_roles())
        if (mapping.has(r))
            roles.push_back({r, Storage::Float});
    return file.decoder(mapping, roles, color.input_converter("", 0))
        .read_all();
}

} // namespace

TEST(Color, InputConversionTouchesColourRolesOnly)
{
    const std::string path = temp_path("color_roles.exr");
    write_exr(render(sphere_scene(), 32, 24), path, {"blender"});
    const GBufferFile file = GBufferFile::open(path);
    const GBuffer original = decode_converted(file, ColorManagement());
    for (const char* space :
         {"ACEScg", "ACES2065-1", "sRGB - Texture", "Linear Rec.709 (sRGB)"}) {
        ColorOptions opt;
        for (Role r : all_roles())
            if (role_is_color(r))
                opt.input_spaces.emplace_back(r, space);
        const GBuffer gb = decode_converted(file, ColorManagement(opt));
        for (Role r : all_roles()) {
            const auto& a = original.plane(r).pixels;
            const auto& b = gb.plane(r).pixels;
            bool same =
                std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
            if (!role_is_color(r))
                EXPECT_TRUE(same)
                    << role_name(r) << " changed when declared " << space;
            else if (r == Role::Albedo &&
                     std::string(space) != "Linear Rec.709 (sRGB)")
                EXPECT_FALSE(same)
                    << "albedo (a saturated red) not converted from " << space;
        }
    }
}

TEST(Color, AcescgToRec709KnownValue)
{
    float red[3] = {1.0f, 0.0f, 0.0f};
    ColorOptions opt;
    opt.input_spaces = {{Role::Albedo, "ACEScg"}};
    ColorManagement(opt).input_converter("", 0)(Role::Albedo, red, 1, 1, 3);
    // AP1 red in linear Rec.709 (Bradford-adapted), per the ACES matrices.
    EXPECT_NEAR(red[0], 1.7051f, 2e-3f);
    EXPECT_NEAR(red[1], -0.1302f, 2e-3f);
    EXPECT_NEAR(red[2], -0.0240f, 2e-3f);
}

TEST(Color, FileColorSpaceIsUsedWhenKnown)
{
    ColorManagement cm;
    EXPECT_EQ(cm.input_space(Role::Albedo, "ACEScg"), "ACEScg");
    EXPECT_EQ(cm.input_space(Role::Albedo, "lin_ap1"), "ACEScg"); // alias
    EXPECT_EQ(cm.input_space(Role::Albedo, "Unknown"), "Linear Rec.709 (sRGB)");
    EXPECT_EQ(cm.input_space(Role::Albedo, ""), "Linear Rec.709 (sRGB)");
}

TEST(Color, UnknownNamesListTheValidOnes)
{
    auto message = [](const ColorOptions& o) {
        try {
            ColorManagement cm(o);
        } catch (const Error& e) {
            EXPECT_EQ(e.exit_code(), 2);
            return std::string(e.what());
        }
        return std::string("no error");
    };
    ColorOptions o;
    o.working_space = "Nope";
    EXPECT_NE(message(o).find("ACEScg"), std::string::npos);
    o = {};
    o.display = "Nope";
    EXPECT_NE(message(o).find("sRGB - Display"), std::string::npos);
    o = {};
    o.view = "Nope";
    EXPECT_NE(message(o).find("Standard, Raw"), std::string::npos);
    o = {};
    o.look = "Nope";
    EXPECT_NE(message(o).find("Ink Contrast"), std::string::npos);
}

TEST(Color, BlenderStudioConfig)
{
    std::string found;
    std::error_code ec;
    for (auto it =
             std::filesystem::recursive_directory_iterator("/usr/share", ec);
         it != std::filesystem::recursive_directory_iterator();
         it.increment(ec)) {
        if (ec)
            break;
        const auto& p = it->path();
        if (p.filename() == "config.ocio" &&
            p.parent_path().filename() == "colormanagement") {
            found = p.string();
            break;
        }
    }
    if (found.empty())
        GTEST_SKIP() << "Blender's OCIO config is not installed (apt-get "
                        "install blender-data)";
    ColorOptions o;
    o.config_path = found;
    o.view = "Filmic";
    ColorManagement cm(o);
    EXPECT_EQ(cm.working_space(), "Linear");
    EXPECT_EQ(cm.display(), "sRGB");
    EXPECT_EQ(cm.param_space(), "sRGB");
    EXPECT_EQ(cm.input_space(Role::Albedo, "Linear"), "Linear");
}
