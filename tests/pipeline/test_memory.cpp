// comicpass tests: rendering without files (comicpass/memory.h): a frame
// kept in memory holds the float EXR output's pixels bit for bit, from a
// file, its bytes, or its channels handed over as planes.
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/strutil.h>
#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/memory.h>
#include <comicpass/plan.h>

#include "synthetic.h"

using namespace comicpass;

namespace {

const std::string shapes = COMICPASS_TESTDATA "/blender/shapes.exr";

struct DefaultRun {
    ParamSet params{all_param_defs()};
    Plan plan{Plan::default_passes(), params};
    WarningList warnings;
    RenderSettings settings;
    DefaultRun()
    {
        settings.plan = &plan;
        settings.params = &params;
        settings.warnings = &warnings;
        settings.threads = 2;
    }
};

// The float EXR the CLI's path writes for `input`, as RGBA floats.
std::vector<float> exr_output(const std::string& input)
{
    const std::string out = testkit::temp_path("memory_reference.exr");
    testkit::render_default_look(input, out, {}, false);
    OIIO::ImageBuf buf(out);
    EXPECT_TRUE(buf.read(0, 0, true, OIIO::TypeFloat)) << buf.geterror();
    std::vector<float> rgba(size_t(buf.spec().width) *
                            size_t(buf.spec().height) * 4);
    buf.get_pixels(OIIO::ROI(buf.spec().x, buf.spec().x + buf.spec().width,
                             buf.spec().y, buf.spec().y + buf.spec().height, 0,
                             1, 0, 4),
                   OIIO::TypeFloat, rgba.data());
    return rgba;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b)
{
    return a.size() == b.size() &&
           std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

std::vector<unsigned char> file_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

} // namespace

TEST(Memory, AFrameInMemoryIsTheExrOutputBitForBit)
{
    DefaultRun run;
    const RenderedImage image =
        render_image(run.settings, default_color_management(), {shapes});
    EXPECT_EQ(image.width, 320);
    EXPECT_EQ(image.height, 180);
    EXPECT_EQ(image.display_width, 320);
    EXPECT_TRUE(same_bits(image.rgba, exr_output(shapes)));
    // The same file's bytes in memory: the same frame.
    const RenderedImage from_bytes = render_image(
        run.settings, default_color_management(), {"", file_bytes(shapes)});
    EXPECT_TRUE(same_bits(from_bytes.rgba, image.rgba));
}

TEST(Memory, PlanesGiveTheFrameOfTheFileTheyWereReadFrom)
{
    OIIO::ImageBuf in(shapes);
    ASSERT_TRUE(in.read(0, 0, true, OIIO::TypeFloat)) << in.geterror();
    const OIIO::ImageSpec& spec = in.spec();
    std::vector<float> pixels(size_t(spec.width) * size_t(spec.height) *
                              size_t(spec.nchannels));
    in.get_pixels(OIIO::ROI::All(), OIIO::TypeFloat, pixels.data());
    GBufferPlanes planes;
    planes.width = spec.width;
    planes.height = spec.height;
    // Interleaved, as a numpy (H, W, C) array would be: strided planes.
    for (int c = 0; c < spec.nchannels; ++c)
        planes.channels.push_back(
            {spec.channel_name(c), pixels.data() + c,
             std::ptrdiff_t(sizeof(float)) * spec.nchannels, 0});
    // The header's own strings (Blender's), not those OpenImageIO makes of
    // the file's structure.
    for (const OIIO::ParamValue& p : spec.extra_attribs)
        if (p.type() == OIIO::TypeString && p.name() != "compression" &&
            !OIIO::Strutil::starts_with(p.name(), "oiio:"))
            planes.metadata.emplace_back(p.name().string(),
                                         std::string(p.get_string()));
    DefaultRun run;
    const RenderedImage image =
        render_image(run.settings, default_color_management(),
                     {"", planes_exr(planes), "planes"});
    EXPECT_TRUE(same_bits(image.rgba, exr_output(shapes)));
}

TEST(Memory, BadPlanesAreUsageErrorsNamingThem)
{
    const float pixel[4] = {};
    GBufferPlanes planes;
    planes.width = 1;
    planes.height = 1;
    EXPECT_NE(testkit::error_of([&] {
                  planes_exr(planes, "node7");
              }).find("node7: no channels"),
              std::string::npos);
    planes.channels = {{"R", pixel}, {"R", pixel}};
    EXPECT_NE(testkit::error_of([&] {
                  planes_exr(planes, "node7");
              }).find("channel 'R' is given twice"),
              std::string::npos);
    planes.channels = {{"R", pixel}};
    planes.metadata = {{"dataWindow", std::string("x")}};
    EXPECT_NE(testkit::error_of([&] {
                  planes_exr(planes, "node7");
              }).find("metadata 'dataWindow' is made from the planes"),
              std::string::npos);
    DefaultRun run;
    const std::string not_exr = testkit::error_of([&] {
        render_image(run.settings, default_color_management(),
                     {"", {'n', 'o', 'p', 'e', '!', '!', '!', '!'}, "blob"});
    });
    EXPECT_NE(not_exr.find("blob"), std::string::npos) << not_exr;
}
