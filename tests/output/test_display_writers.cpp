// comicpass tests: PNG and JPEG written with libpng and libjpeg-turbo: the
// same pixels OpenImageIO's writers gave, 16-bit PNG, the metadata chunks
// and markers, the JPEG quality, and clear errors with no file left.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/error.h>

#include "output/frame_writer.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

// A 40x24 frame with every 8-bit level of the display reached somewhere:
// red ramps along x, green along y, blue is a fine checker, alpha ramps.
const Region window(0, 40, 0, 24);

void write_frame(const OutputOptions& options,
                 const ColorManagement& color = default_color_management(),
                 bool opaque = false)
{
    FrameWriter writer(InputHeader(), {}, options, color, window, window, {});
    Canvas frame(window, window, {}, false, 8);
    for (int y0 = 0; y0 < 24; y0 += 8) {
        frame.set_rows(y0, y0 + 8);
        for (int y = y0; y < y0 + 8; ++y)
            for (int x = 0; x < 40; ++x) {
                float* p = frame.rgba(x, y);
                const float a = opaque ? 1.0f : 0.25f + 0.75f * float(x) / 39;
                p[0] = a * float(x) / 39;
                p[1] = a * float(y) / 23;
                p[2] = a * float((x + y) % 2) * 0.7f;
                p[3] = a;
            }
        writer.write(frame);
    }
    writer.finish();
}

std::string file_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

// The chunk types of a PNG, in order.
std::vector<std::string> png_chunks(const std::string& path)
{
    const std::string bytes = file_bytes(path);
    std::vector<std::string> chunks;
    for (size_t at = 8; at + 8 <= bytes.size();) {
        const auto* p = reinterpret_cast<const unsigned char*>(&bytes[at]);
        const size_t length = size_t(p[0]) << 24 | size_t(p[1]) << 16 |
                              size_t(p[2]) << 8 | size_t(p[3]);
        chunks.push_back(bytes.substr(at + 4, 4));
        at += 12 + length;
    }
    return chunks;
}

// As stored: OpenImageIO would otherwise premultiply a PNG's colour on
// reading, at the file's precision.
OIIO::ImageBuf read(const std::string& path)
{
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    OIIO::ImageBuf image(path, 0, 0, nullptr, &config);
    EXPECT_TRUE(image.read(0, 0, true, OIIO::TypeUnknown)) << image.geterror();
    return image;
}

bool same_pixels(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b)
{
    const OIIO::ImageBufAlgo::CompareResults r =
        OIIO::ImageBufAlgo::compare(a, b, 0.0f, 0.0f);
    return !r.error && r.nfail == 0 && r.maxerror == 0.0;
}

} // namespace

TEST(DisplayWriters, PngPixelsAreOpenImageIOsAndTheFileSaysSrgb)
{
    OutputOptions options;
    options.path = temp_path("direct.png");
    write_frame(options);
    const OIIO::ImageBuf ours = read(options.path);
    ASSERT_EQ(ours.spec().format, OIIO::TypeUInt8);
    ASSERT_EQ(ours.spec().nchannels, 4);
    // The same bytes through OpenImageIO's PNG writer read back the same.
    const std::string theirs_path = temp_path("direct_oiio.png");
    ASSERT_TRUE(ours.write(theirs_path));
    EXPECT_TRUE(same_pixels(ours, read(theirs_path)));
    EXPECT_EQ(ours.spec().get_string_attribute("Software"),
              "comicpass " COMICPASS_VERSION);
    EXPECT_EQ(ours.spec().get_string_attribute("oiio:ColorSpace"),
              "sRGB - Display");
    const std::vector<std::string> chunks = png_chunks(options.path);
    EXPECT_EQ(std::count(chunks.begin(), chunks.end(), "sRGB"), 1);
    EXPECT_EQ(std::count(chunks.begin(), chunks.end(), "pHYs"), 1);
    EXPECT_EQ(chunks.back(), "IEND");
    // Unassociated alpha: at x = 39 alpha is 1 and red is 1 (255).
    EXPECT_EQ(ours.getchannel(39, 0, 0, 0), 1.0f);
    EXPECT_NEAR(ours.getchannel(0, 0, 0, 3), 0.25f, 0.5f / 255);
}

TEST(DisplayWriters, SixteenBitPngHoldsTheEightBitValuesAndMore)
{
    OutputOptions eight, sixteen;
    eight.path = temp_path("depth8.png");
    sixteen.path = temp_path("depth16.png");
    sixteen.display_bits = 16;
    write_frame(eight);
    write_frame(sixteen);
    const OIIO::ImageBuf a = read(eight.path), b = read(sixteen.path);
    ASSERT_EQ(b.spec().format, OIIO::TypeUInt16);
    int finer = 0;
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 40; ++x)
            for (int c = 0; c < 4; ++c) {
                const float v8 = a.getchannel(x, y, 0, c),
                            v16 = b.getchannel(x, y, 0, c);
                EXPECT_NEAR(v8, v16, 0.5f / 255 + 1e-6f) << x << "," << y;
                finer += std::fabs(v16 * 255 - std::round(v16 * 255)) > 0.01f;
            }
    // Most values fall between two 8-bit levels: the 16 bits are real.
    EXPECT_GT(finer, 40 * 24 * 2);
}

TEST(DisplayWriters, RawViewPngHasNoColourChunk)
{
    ColorOptions raw;
    raw.view = "Raw";
    OutputOptions options;
    options.path = temp_path("raw_view.png");
    write_frame(options, ColorManagement(raw));
    const std::vector<std::string> chunks = png_chunks(options.path);
    EXPECT_EQ(std::count(chunks.begin(), chunks.end(), "sRGB"), 0);
    EXPECT_EQ(std::count(chunks.begin(), chunks.end(), "gAMA"), 0);
    EXPECT_EQ(read(options.path).spec().get_string_attribute("oiio:ColorSpace"),
              "Raw");
}

TEST(DisplayWriters, JpegIsOpenImageIOsAtItsQualityAndKeepsTheSoftwareName)
{
    OutputOptions png, jpeg;
    png.path = temp_path("direct_rgb.png");
    jpeg.path = temp_path("direct.jpg");
    write_frame(png, default_color_management(), true);
    write_frame(jpeg, default_color_management(), true);
    // OpenImageIO's JPEG writer at quality 95, given the same 8-bit RGB.
    OIIO::ImageBuf rgb = OIIO::ImageBufAlgo::channels(read(png.path), 3, {});
    rgb.specmod().attribute("Compression", "jpeg:95");
    const std::string theirs = temp_path("direct_oiio.jpg");
    ASSERT_TRUE(rgb.write(theirs));
    const OIIO::ImageBuf ours = read(jpeg.path);
    EXPECT_TRUE(same_pixels(ours, read(theirs)));
    EXPECT_EQ(ours.spec().get_string_attribute("Software"),
              "comicpass " COMICPASS_VERSION);
    EXPECT_EQ(ours.spec().get_string_attribute("IPTC:OriginatingProgram"),
              "comicpass " COMICPASS_VERSION);
    EXPECT_EQ(ours.spec().get_string_attribute("jpeg:subsampling"), "4:2:0");
    // A lower quality is a smaller file, and further from the PNG.
    OutputOptions low = jpeg;
    low.path = temp_path("direct_q40.jpg");
    low.jpeg_quality = 40;
    write_frame(low, default_color_management(), true);
    EXPECT_LT(std::filesystem::file_size(low.path),
              std::filesystem::file_size(jpeg.path));
    const auto error = [&](const std::string& path) {
        return OIIO::ImageBufAlgo::compare(read(path), rgb, 0.0f, 0.0f)
            .meanerror;
    };
    EXPECT_GT(error(low.path), error(jpeg.path));
}

TEST(DisplayWriters, BadSettingsAreUsageErrors)
{
    const auto usage_error = [](const OutputOptions& options) {
        try {
            write_frame(options);
        } catch (const Error& e) {
            EXPECT_EQ(e.exit_code(), 2) << e.what();
            return e.setting().key + ": " + e.what();
        }
        return std::string("no error");
    };
    OutputOptions jpeg16;
    jpeg16.path = temp_path("sixteen.jpg");
    jpeg16.display_bits = 16;
    EXPECT_EQ(usage_error(jpeg16),
              "output: JPEG holds 8 bits per sample; found --bits 16 (write "
              ".png or .tif for 16 bits)");
    OutputOptions twelve;
    twelve.path = temp_path("twelve.png");
    twelve.display_bits = 12;
    EXPECT_EQ(usage_error(twelve), "bits: expected 8 or 16 bits per sample");
    OutputOptions quality;
    quality.path = temp_path("quality.jpg");
    quality.jpeg_quality = 0;
    EXPECT_EQ(usage_error(quality),
              "quality: expected a JPEG quality from 1 to 100");
}

TEST(DisplayWriters, AFolderThatIsNotThereIsAnOutputErrorNamingTheFile)
{
    for (const char* name : {"out.png", "out.jpg"}) {
        OutputOptions options;
        options.path = temp_path("no_such_folder/") + name;
        try {
            write_frame(options);
            FAIL() << name;
        } catch (const Error& e) {
            EXPECT_EQ(e.exit_code(), 1);
            EXPECT_NE(std::string(e.what()).find(options.path +
                                                 ": cannot create a file in " +
                                                 temp_path("no_such_folder")),
                      std::string::npos)
                << e.what();
            EXPECT_NE(std::string(e.what()).find("No such file or directory"),
                      std::string::npos)
                << e.what();
        }
        EXPECT_FALSE(std::filesystem::exists(temp_path("no_such_folder")));
    }
}

// A write cut short anywhere, its last bytes included (where OpenEXR's
// and libtiff's closing writes had their failures ignored), is an output
// error saying why, and the file that was there is kept; with room, the
// file is the one written without a limit, byte for byte (TIFF included:
// it carries no time of writing).
TEST(DisplayWriters, EveryFormatReportsAWriteCutShortAndKeepsTheOldFile)
{
    for (const char* name : {"cut.exr", "cut.png", "cut.jpg", "cut.tif"}) {
        OutputOptions options;
        options.path = temp_path(std::string("whole_") + name);
        write_frame(options);
        const std::string whole = file_bytes(options.path);
        ASSERT_GT(whole.size(), 100u) << name;
        options.path = temp_path(name);
        const size_t size = whole.size();
        for (size_t limit :
             {size_t(0), size / 3, size / 2, size - 64, size - 1, size}) {
            std::ofstream(options.path, std::ios::binary) << "the old frame";
            try {
                const FileSizeLimit cut(limit);
                write_frame(options);
                EXPECT_EQ(limit, size) << name << " cut at " << limit;
                EXPECT_EQ(file_bytes(options.path), whole) << name;
            } catch (const Error& e) {
                EXPECT_LT(limit, size) << name;
                EXPECT_EQ(e.exit_code(), 1);
                EXPECT_NE(std::string(e.what()).find(
                              options.path +
                              ": could not write the image: File too large"),
                          std::string::npos)
                    << e.what();
                EXPECT_EQ(file_bytes(options.path), "the old frame")
                    << name << " cut at " << limit;
            }
        }
    }
}
