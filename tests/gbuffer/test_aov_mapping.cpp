// comicpass tests: channels bound to roles: renderer presets, detection,
// overrides.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <comicpass/error.h>

#include "gbuffer/gbuffer_file.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(AovMapping, EveryNamingConventionIsDetected)
{
    GBuffer src = render(sphere_scene(), 40, 30);
    struct Case {
        const char* naming;
        const char* preset;
    } cases[] = {{"blender", "blender"},
                 {"blender4", "blender"},
                 {"arnold", "arnold"},
                 {"generic", "generic"}};
    for (const Case& c : cases) {
        std::string path =
            temp_path(std::string("naming_") + c.naming + ".exr");
        write_exr(src, path, {c.naming});
        GBufferFile file = GBufferFile::open(path);
        AovMapping m = file.map_aovs({});
        EXPECT_EQ(m.preset->name, c.preset) << c.naming;
        for (Role r : all_roles())
            EXPECT_TRUE(m.has(r)) << c.naming << " " << role_name(r) << ": "
                                  << m.problems[int(r)];
        expect_same_planes(read_all(path), src);
    }
}

TEST(AovMapping, MissingRolesAreListedTogether)
{
    GBuffer src = render(sphere_scene(), 20, 20);
    write_exr(
        src, temp_path("partial.exr"),
        {"blender", false, false, false, false, {Role::Beauty, Role::Alpha}});
    GBufferFile file = GBufferFile::open(temp_path("partial.exr"));
    AovMapping m = file.map_aovs({});
    try {
        std::vector<MissingRole> missing;
        for (Role r : {Role::Position, Role::Normal, Role::Alpha})
            if (!m.has(r))
                missing.push_back({r, "outline"});
        check_missing_roles(file.name(), file.channels(), m, missing);
        FAIL() << "no error";
    } catch (const Error& e) {
        std::string msg = e.what();
        EXPECT_EQ(e.kind(), ErrorKind::Input);
        EXPECT_NE(msg.find("missing 2 AOVs"), std::string::npos) << msg;
        EXPECT_NE(msg.find("position (needed by outline): looked for Position"),
                  std::string::npos)
            << msg;
        EXPECT_NE(msg.find("normal (needed by outline)"), std::string::npos)
            << msg;
        EXPECT_NE(msg.find("Passes > Data > Position"), std::string::npos)
            << msg;
        EXPECT_NE(msg.find("the file has layers: ViewLayer.Combined"),
                  std::string::npos)
            << msg;
    }
}

TEST(AovMapping, AovOverrideRebindsARole)
{
    GBuffer src = render(sphere_scene(), 20, 20);
    write_exr(src, temp_path("override.exr"), {"blender"});
    GBufferFile file = GBufferFile::open(temp_path("override.exr"));
    MappingOptions opt;
    opt.overrides = {{Role::Albedo, "ViewLayer.Combined"}};
    AovMapping m = file.map_aovs(opt);
    EXPECT_TRUE(m[Role::Albedo]->overridden);
    EXPECT_EQ(m[Role::Albedo]->layer, "ViewLayer.Combined");
    opt.overrides = {{Role::Albedo, "NoSuchLayer"}};
    EXPECT_THROW(file.map_aovs(opt), Error);
}

TEST(AovMapping, TheRootLayerIsNamedAsTheMessagesNameIt)
{
    // A beauty-only file's colour is in the root layer, which messages and
    // --list-aovs call <root>: --aov albedo=<root> binds it.
    GBufferFile file = GBufferFile::open(
        COMICPASS_TESTDATA "/external/Beachball_singlepart.0001.exr");
    MappingOptions opt;
    opt.overrides = {{Role::Albedo, "<root>"}};
    AovMapping m = file.map_aovs(opt);
    ASSERT_TRUE(m.has(Role::Albedo));
    EXPECT_TRUE(m[Role::Albedo]->overridden);
    EXPECT_EQ(m[Role::Albedo]->layer, "");
    ASSERT_EQ(m[Role::Albedo]->channels.size(), 3u);
    EXPECT_EQ(file.channels()[size_t(m[Role::Albedo]->channels[0])].name, "R");
}

TEST(AovMapping, BlenderTestdataHasEveryRole)
{
    GBufferFile file =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/shapes.exr");
    AovMapping m = file.map_aovs({});
    EXPECT_EQ(m.preset->name, "blender");
    EXPECT_TRUE(m.auto_detected);
    for (Role r : all_roles())
        EXPECT_TRUE(m.has(r)) << role_name(r);
    EXPECT_EQ(m[Role::Normal]->space, Space::World);
}

TEST(AovMapping, RendererDetectedFromTheHeaderThenTheLayers)
{
    struct Case {
        const char* file;
        const char* preset;
        const char* why;
    };
    for (const Case& c : {
             // Karma's root RGBA fits every preset: husk's statistics
             // name it.
             Case{"/external/capi_karma_cpu_solaris_one_crypto.exr", "karma",
                  "renderMemory_s"},
             // Arnold Cryptomatte layers look like no preset's names.
             Case{"/external/capi_arnold_three_crypto.exr", "arnold",
                  "arnold/"},
             Case{"/blender/shapes.exr", "blender", "BlenderMultiChannel"},
             // A photograph: nothing to go on, so generic advice.
             Case{"/external/ScanLines_Carrots.exr", "generic",
                  "no renderer named"},
         }) {
        GBufferFile file =
            GBufferFile::open(COMICPASS_TESTDATA + std::string(c.file));
        const AovMapping m = file.map_aovs({});
        EXPECT_EQ(m.preset->name, c.preset) << c.file;
        EXPECT_NE(m.detection.find(c.why), std::string::npos)
            << c.file << ": " << m.detection;
    }
    // Without a header mark, the layers decide: Arnold's names.
    GBuffer gb = render(sphere_scene(), 16, 12);
    const std::string path = temp_path("arnold_names.exr");
    write_exr(gb, path, Layout{"arnold"});
    const AovMapping m = GBufferFile::open(path).map_aovs({});
    EXPECT_EQ(m.preset->name, "arnold");
    EXPECT_NE(m.detection.find("layer names"), std::string::npos);
}
