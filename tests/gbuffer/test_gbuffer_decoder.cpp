// comicpass tests: decoding G-buffers in every layout renderers write.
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
#include "util/luminance.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(GBufferDecoder, SinglePartAndMultiPartGiveTheSameBuffer)
{
    GBuffer src = render(sphere_scene(), 48, 32);
    write_exr(src, temp_path("single.exr"), {"blender"});
    write_exr(src, temp_path("multi.exr"), {"blender", true});
    GBuffer a = read_all(temp_path("single.exr"));
    GBuffer b = read_all(temp_path("multi.exr"));
    expect_same_planes(a, b);
    expect_same_planes(a, src);
}

TEST(GBufferDecoder, HalfTiledAndUintChannels)
{
    GBuffer src = render(sphere_scene(), 50, 37); // not a tile multiple
    write_exr(src, temp_path("scan.exr"),
              {"arnold", false, false, false, true});
    write_exr(src, temp_path("tiled.exr"),
              {"arnold", false, true, false, true});
    write_exr(src, temp_path("half.exr"), {"arnold", false, true, true, true});
    GBuffer scan = read_all(temp_path("scan.exr"));
    expect_same_planes(scan, read_all(temp_path("tiled.exr")));
    expect_same_planes(scan, read_all(temp_path("half.exr")), 1e-3f);
    // Integer IDs keep their values rather than being normalised.
    float max_id = 0;
    for (float v : scan.plane(Role::ObjectId).pixels)
        max_id = std::max(max_id, v);
    EXPECT_EQ(max_id, 1.0f);
}

TEST(GBufferDecoder, HalfValuesDecodeExactlyAndSanitised)
{
    // Every kind of half (NaN, infinities, signed zeros, subnormals, the
    // largest, ordinary values) at every position of the 8-wide vector
    // unpack and of the scalar tail (a row of 37): each decodes to its
    // exact float, NaN to 0 and an infinity to +-1e30.
    const float kinds[] = {std::nanf(""), INFINITY, -INFINITY, -0.0f,
                           0.0f,          5.96e-8f, -6.1e-5f,  65504.0f,
                           -65504.0f,     1.0f / 3, 2.5f};
    GBuffer src = render(sphere_scene(), 37, 3);
    PixelVector& p = src.plane(Role::Position).pixels;
    for (size_t i = 0; i < p.size(); ++i)
        p[i] = kinds[(i * 7 + i / 5) % std::size(kinds)];
    Layout half{"blender"};
    half.half = true;
    write_exr(src, temp_path("half_kinds.exr"), half);
    const GBuffer gb = read_all(temp_path("half_kinds.exr"));
    const PixelVector& got = gb.plane(Role::Position).pixels;
    ASSERT_EQ(got.size(), p.size());
    for (size_t i = 0; i < p.size(); ++i) {
        const float h = float(Imath::half(p[i]));
        const float want = std::isnan(h) ? 0.0f : std::clamp(h, -1e30f, 1e30f);
        uint32_t a, b;
        std::memcpy(&a, &got[i], 4);
        std::memcpy(&b, &want, 4);
        ASSERT_EQ(a, b) << "value " << i << ": " << p[i] << " decoded as "
                        << got[i] << ", expected " << want;
    }
}

TEST(GBufferDecoder, DataAndDisplayWindowsAreKept)
{
    GBuffer src = render(sphere_scene(), 40, 30, {-6, -4});
    write_exr(src, temp_path("overscan.exr"), {"blender"});
    GBuffer gb = read_all(temp_path("overscan.exr"));
    EXPECT_EQ(gb.data_window(), Region(-6, 34, -4, 26));
    EXPECT_EQ(gb.display_window(), Region(0, 40, 0, 30));
    expect_same_planes(gb, src);
    // at() addresses absolute coordinates.
    EXPECT_EQ(gb.at(Role::Depth, -6, -4), gb.plane(Role::Depth).pixels.data());
}

TEST(GBufferDecoder, OnlyRequestedRolesAreDecoded)
{
    GBuffer src = render(sphere_scene(), 20, 20);
    write_exr(src, temp_path("roles.exr"), {"blender"});
    GBufferFile file = GBufferFile::open(temp_path("roles.exr"));
    GBuffer gb = decode(file, file.map_aovs({}), {Role::Normal});
    EXPECT_TRUE(gb.has(Role::Normal));
    for (Role r : all_roles())
        if (r != Role::Normal)
            EXPECT_FALSE(gb.has(r)) << role_name(r);
}

TEST(GBufferDecoder, NonFiniteValuesAreSanitised)
{
    GBuffer src = render(sphere_scene(), 16, 16);
    for (Role r : all_roles()) {
        RolePlane& p = src.plane(r);
        p.pixels[0] = std::nanf("");
        p.pixels[1 % p.pixels.size()] = INFINITY;
    }
    write_exr(src, temp_path("nan.exr"), {"blender"});
    GBuffer gb = read_all(temp_path("nan.exr"));
    for (Role r : all_roles())
        for (float v : gb.plane(r).pixels)
            ASSERT_TRUE(std::isfinite(v)) << role_name(r);
}

TEST(GBufferDecoder, EveryCompressionDecodesAsOpenExrDoes)
{
    // The reader decodes scanline chunks itself (Core's decompression, its
    // own ZIP unfilter and line unpacking): every compression, in float and
    // half, gives the uncompressed file's planes where the compression is
    // lossless, and OpenEXR's own C++ decoding (through OpenImageIO) of the
    // same file where it is lossy.
    const GBuffer src = render(sphere_scene(), 70, 37);
    const std::vector<Role> roles = {Role::Position, Role::Normal, Role::Depth,
                                     Role::ObjectId, Role::Uv};
    for (const bool half : {false, true}) {
        Layout layout{"blender"};
        layout.half = half;
        layout.uint_ids = true;
        layout.compression = "none";
        write_exr(src, temp_path("compression_none.exr"), layout);
        GBufferFile plain =
            GBufferFile::open(temp_path("compression_none.exr"));
        const GBuffer want = decode(plain, plain.map_aovs({}), roles);
        for (const char* compression : {"rle", "zips", "zip", "piz", "pxr24",
                                        "b44", "b44a", "dwaa", "dwab"}) {
            SCOPED_TRACE(std::string(compression) +
                         (half ? " half" : " float"));
            layout.compression = compression;
            const std::string path =
                temp_path(std::string("compression_") + compression + ".exr");
            write_exr(src, path, layout);
            GBufferFile file = GBufferFile::open(path);
            const GBuffer got = decode(file, file.map_aovs({}), roles);
            const std::string c = compression;
            const bool lossy = c == "pxr24" || c == "dwaa" || c == "dwab" ||
                               ((c == "b44" || c == "b44a") && half);
            if (!lossy) {
                expect_same_planes(got, want);
                continue;
            }
            // Depth, the way OpenEXR's C++ library decodes it.
            OIIO::ImageBuf ref(path);
            ASSERT_TRUE(ref.read(0, 0, true, OIIO::TypeFloat));
            const int z = ref.spec().channelindex("ViewLayer.Depth.Z");
            ASSERT_GE(z, 0);
            size_t differ = 0;
            for (int y = 0; y < 37; ++y)
                for (int x = 0; x < 70; ++x) {
                    const float r = ref.getchannel(x, y, 0, z);
                    const float g = *got.at(Role::Depth, x, y);
                    differ += !(r == g || (r > 1e30f && g >= 1e30f));
                }
            EXPECT_EQ(differ, 0u);
        }
    }
}

// A DWAA part is decoded by OpenEXR's C++ library from the part as Core
// rewrites it, whose header must keep names past 31 characters (renderers'
// Cryptomatte attributes have them).
TEST(GBufferDecoder, RewrappedPartsKeepLongNames)
{
    const GBuffer src = render(sphere_scene(), 40, 24);
    Layout layout{"blender"};
    const std::string plain = temp_path("long_names_plain.exr");
    write_exr(src, plain, layout);
    OIIO::ImageBuf buf(plain);
    ASSERT_TRUE(buf.read(0, 0, true, OIIO::TypeFloat));
    buf.specmod().attribute(
        "cryptomatte/0123456/a_name_well_past_31_characters", "value");
    buf.specmod().attribute("compression", "dwaa");
    const std::string path = temp_path("long_names_dwaa.exr");
    ASSERT_TRUE(buf.write(path));
    GBufferFile file = GBufferFile::open(path);
    const GBuffer got = decode(file, file.map_aovs({}), {Role::Depth});
    OIIO::ImageBuf ref(path);
    ASSERT_TRUE(ref.read(0, 0, true, OIIO::TypeFloat));
    const int z = ref.spec().channelindex("ViewLayer.Depth.Z");
    ASSERT_GE(z, 0);
    size_t differ = 0;
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 40; ++x) {
            const float r = ref.getchannel(x, y, 0, z);
            const float g = *got.at(Role::Depth, x, y);
            differ += !(r == g || (r > 1e30f && g >= 1e30f));
        }
    EXPECT_EQ(differ, 0u);
}

TEST(GBufferDecoder, StdinStyleMemoryReadMatchesFile)
{
    GBuffer src = render(sphere_scene(), 24, 24);
    write_exr(src, temp_path("mem.exr"), {"blender"});
    std::ifstream in(temp_path("mem.exr"), std::ios::binary);
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), {});
    GBufferFile file = GBufferFile::open_memory("<stdin>", bytes);
    AovMapping m = file.map_aovs({});
    GBuffer gb = decode(file, m, {Role::Position, Role::Normal, Role::Uv});
    expect_same_planes(gb, [&] {
        GBufferFile f2 = GBufferFile::open(temp_path("mem.exr"));
        return decode(f2, f2.map_aovs({}),
                      {Role::Position, Role::Normal, Role::Uv});
    }());
}

TEST(GBufferDecoder, SlidingWindowRowsMatchTheWholeFrame)
{
    // Scanline and tiled (16x16 tiles): a window of 40 rows sliding by 24,
    // decoding only its new rows, holds exactly the whole frame's values,
    // with the light passes kept as luminance either way; so do two
    // windows taking turns, each copying the rows the other holds (as the
    // next strip's window is filled while the passes read this one's).
    GBuffer src = render(sphere_scene(), 37, 101, {3, -5});
    for (const bool two_windows : {false, true})
        for (bool tiled : {false, true}) {
            const std::string path =
                temp_path(tiled ? "slide_tiled.exr" : "slide.exr");
            write_exr(src, path, {"blender", false, tiled});
            GBufferFile file = GBufferFile::open(path);
            AovMapping m = file.map_aovs({});
            std::vector<Role> roles;
            std::vector<RoleRequest> requests;
            for (Role r : all_roles())
                if (m.has(r)) {
                    roles.push_back(r);
                    requests.push_back({r, r == Role::DiffuseLight
                                               ? Storage::Luminance
                                               : Storage::Float});
                }
            GBufferDecoder decoder = file.decoder(m, requests);
            const GBuffer whole = decoder.read_all();
            ASSERT_EQ(whole.plane(Role::DiffuseLight).channels, 1);
            GBuffer windows[2] = {decoder.make_window(40),
                                  decoder.make_window(40)};
            const Region dw = whole.data_window();
            int checked_rows = 0;
            for (int top = dw.ybegin, k = 0; top < dw.yend; top += 24, ++k) {
                const int end = std::min(dw.yend, top + 40);
                GBuffer& window = windows[two_windows ? k % 2 : 0];
                const int first_new =
                    two_windows && k > 0
                        ? window.hold_rows_from(windows[(k + 1) % 2], top, end)
                        : window.slide_rows(top, end);
                EXPECT_EQ(first_new,
                          top == dw.ybegin ? top : std::min(end, top + 16));
                decoder.read_rows(window, first_new, end);
                ASSERT_EQ(window.rows_begin(), top);
                ASSERT_EQ(window.rows_end(), end);
                for (Role r : roles)
                    for (int y = top; y < end; ++y) {
                        const size_t n = size_t(dw.width()) *
                                         size_t(whole.plane(r).channels);
                        ASSERT_EQ(0, std::memcmp(window.at(r, dw.xbegin, y),
                                                 whole.at(r, dw.xbegin, y),
                                                 n * sizeof(float)))
                            << role_name(r) << " row " << y
                            << (tiled ? " (tiled)" : "")
                            << (two_windows ? " (two windows)" : "");
                    }
                checked_rows += end - top;
            }
            EXPECT_GT(checked_rows, dw.height());
        }
}

TEST(GBufferDecoder, LuminanceChromaReadsAsColour)
{
    // OpenEXR's Flowers: Y at full resolution, RY and BY at half. OpenEXR's
    // RGBA interface rebuilds RGB, whose luminance must be the file's Y.
    const std::string path =
        COMICPASS_TESTDATA "/external/LuminanceChroma_Flowers.exr";
    GBufferFile file = GBufferFile::open(path);
    const AovMapping m = file.map_aovs({});
    ASSERT_TRUE(m.has(Role::Beauty));
    const GBuffer gb = decode(file, m, {Role::Beauty});

    Imf::InputFile raw(path.c_str());
    const Imath::Box2i dw = raw.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    std::vector<Imath::half> y(size_t(w) * size_t(h));
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::HALF,
                              reinterpret_cast<char*>(y.data() - dw.min.x -
                                                      dw.min.y * w),
                              sizeof(Imath::half), sizeof(Imath::half) * w));
    raw.setFrameBuffer(fb);
    raw.readPixels(dw.min.y, dw.max.y);

    double error = 0, total = 0;
    size_t coloured = 0;
    for (int py = dw.min.y; py <= dw.max.y; ++py)
        for (int px = dw.min.x; px <= dw.max.x; ++px) {
            const glm::vec3 rgb = gb.vec3(Role::Beauty, px, py);
            const float luma = luminance(rgb.r, rgb.g, rgb.b);
            const float expected =
                float(y[size_t((py - dw.min.y) * w + (px - dw.min.x))]);
            error += std::abs(luma - expected);
            total += expected;
            coloured += std::abs(rgb.r - rgb.b) > 0.05f * expected;
        }
    EXPECT_LT(error / total, 0.02) << "luminance of the rebuilt RGB vs Y";
    EXPECT_GT(coloured, size_t(w) * size_t(h) / 4) << "it is not grey";
}

TEST(GBufferDecoder, OneLuminanceChannelIsAGreyBeauty)
{
    const std::string path = temp_path("grey_y.exr");
    {
        OIIO::ImageSpec spec(4, 3, 1, OIIO::TypeHalf);
        spec.channelnames = {"Y"};
        std::vector<float> pixels(12);
        for (size_t i = 0; i < pixels.size(); ++i)
            pixels[i] = float(i) / 16;
        auto out = OIIO::ImageOutput::create(path);
        ASSERT_TRUE(out && out->open(path, spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, pixels.data()));
        out->close();
    }
    for (const MappingOptions& options :
         {MappingOptions{}, MappingOptions{"", {{Role::Beauty, "Y"}}}}) {
        GBufferFile file = GBufferFile::open(path);
        const AovMapping m = file.map_aovs(options);
        ASSERT_TRUE(m.has(Role::Beauty));
        const GBuffer gb = decode(file, m, {Role::Beauty});
        for (int i = 0; i < 12; ++i) {
            const glm::vec3 c = gb.vec3(Role::Beauty, i % 4, i / 4);
            EXPECT_FLOAT_EQ(c.r, float(i) / 16);
            EXPECT_FLOAT_EQ(c.g, c.r);
            EXPECT_FLOAT_EQ(c.b, c.r);
        }
    }
}
