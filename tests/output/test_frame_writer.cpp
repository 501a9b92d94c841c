// comicpass tests: the writer: EXR round trips of the frame, masks and
// kept layers; display formats; never a partial file.
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include <OpenEXR/ImfThreading.h>
#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/error.h>

#include "output/frame_writer.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

// A 6x4 frame whose pixel (x, y) is (x/8, y/8, 0.5, 1), with one mask of
// x/6, held as two strips.
const Region window(0, 6, 0, 4);

void fill(Canvas& frame)
{
    for (int y = frame.rows_begin(); y < frame.rows_end(); ++y)
        for (int x = 0; x < 6; ++x) {
            float* p = frame.rgba(x, y);
            p[0] = float(x) / 8;
            p[1] = float(y) / 8;
            p[2] = 0.5f;
            p[3] = 1.0f;
            *frame.mask(0, x, y) = float(x) / 6;
        }
}

void write_two_strips(FrameWriter& writer)
{
    Canvas frame(window, window, {"flat"}, true, 2);
    for (int y0 : {0, 2}) {
        frame.set_rows(y0, y0 + 2);
        fill(frame);
        writer.write(frame);
    }
    writer.finish();
}

InputHeader header_with_one_layer()
{
    InputHeader input;
    input.datetime = "2026:01:02 03:04:05";
    PartHeader part;
    part.data_window = part.display_window = window;
    part.channels = {{"Z", SampleType::Float}};
    input.parts.push_back({part, {"depth.Z"}});
    return input;
}

// The kept layer's rows: depth.Z = 100 y + x.
std::vector<unsigned char> kept_rows(int, int y0, int y1)
{
    std::vector<float> values;
    for (int y = y0; y < y1; ++y)
        for (int x = 0; x < 6; ++x)
            values.push_back(float(100 * y + x));
    std::vector<unsigned char> bytes(values.size() * sizeof(float));
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return bytes;
}

} // namespace

TEST(FrameWriter, ExrRoundTripsFrameMasksAndKeptLayers)
{
    const std::string path = temp_path("writer_roundtrip.exr");
    OutputOptions options;
    options.path = path;
    options.data_type = SampleType::Float;
    options.masks = true;
    options.keep_layers = true;
    FrameWriter writer(header_with_one_layer(), kept_rows, options,
                       default_color_management(), window, window, {"flat"});
    write_two_strips(writer);
    OIIO::ImageBuf out(path);
    ASSERT_TRUE(out.read()) << out.geterror();
    const OIIO::ImageSpec& spec = out.spec();
    ASSERT_EQ(spec.nchannels, 6);
    // EXR stores channels sorted by name: look them up.
    const int mask = spec.channelindex("masks.flat"),
              depth = spec.channelindex("depth.Z");
    ASSERT_GE(mask, 0);
    ASSERT_GE(depth, 0);
    EXPECT_EQ(spec.get_string_attribute("DateTime"), "2026:01:02 03:04:05");
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 6; ++x) {
            EXPECT_FLOAT_EQ(out.getchannel(x, y, 0, 0), float(x) / 8);
            EXPECT_FLOAT_EQ(out.getchannel(x, y, 0, 1), float(y) / 8);
            EXPECT_FLOAT_EQ(out.getchannel(x, y, 0, mask), float(x) / 6);
            EXPECT_FLOAT_EQ(out.getchannel(x, y, 0, depth), float(100 * y + x));
        }
}

TEST(FrameWriterDeathTest, AnExrWriterStartsOpenExrsPoolWhereNothingHad)
{
    // OpenEXR's C++ writer compresses on its pool, which is off until
    // sized: the command line sizes it as it starts, a Python render does
    // not, so the writer does. In a process of its own (the test binary
    // run again for this test alone), where nothing has sized it yet.
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_EXIT(
        {
            if (Imf::globalThreadCount() != 0)
                std::_Exit(2);
            OutputOptions options;
            options.path = temp_path("writer_pool.exr");
            options.threads = 2;
            FrameWriter writer(InputHeader(), {}, options,
                               default_color_management(), window, window,
                               {"flat"});
            write_two_strips(writer);
            std::_Exit(Imf::globalThreadCount() == 2 ? 0 : 1);
        },
        ::testing::ExitedWithCode(0), "");
}

TEST(FrameWriter, PngGoesThroughTheDisplayTransform)
{
    const std::string path = temp_path("writer_display.png");
    OutputOptions options;
    options.path = path;
    FrameWriter writer(InputHeader(), {}, options, default_color_management(),
                       window, window, {"flat"});
    write_two_strips(writer);
    OIIO::ImageBuf out(path);
    ASSERT_TRUE(out.read()) << out.geterror();
    EXPECT_EQ(out.spec().format, OIIO::TypeUInt8);
    // Linear 0.5 is sRGB 0.735 (188/255).
    EXPECT_NEAR(out.getchannel(0, 0, 0, 2), 188.0f / 255, 1.5f / 255);
}

TEST(FrameWriter, AWriterDestroyedUnfinishedLeavesNoFile)
{
    const std::string path = temp_path("writer_partial.exr");
    std::filesystem::remove(path);
    OutputOptions options;
    options.path = path;
    {
        FrameWriter writer(InputHeader(), {}, options,
                           default_color_management(), window, window,
                           {"flat"});
        Canvas frame(window, window, {"flat"}, true, 2);
        frame.set_rows(0, 2);
        fill(frame);
        writer.write(frame);
    }
    EXPECT_FALSE(std::filesystem::exists(path));
    for (const auto& entry : std::filesystem::directory_iterator(temp_path("")))
        EXPECT_EQ(entry.path().filename().string().find(
                      ".writer_partial.exr.comicpass"),
                  std::string::npos)
            << entry.path();
}

TEST(FrameWriter, MasksNeedAnExrOutput)
{
    OutputOptions options;
    options.path = temp_path("writer_masks.png");
    options.masks = true;
    try {
        FrameWriter writer(InputHeader(), {}, options,
                           default_color_management(), window, window,
                           {"flat"});
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.setting().key, "output");
        EXPECT_EQ(e.exit_code(), 2);
    }
}
