// comicpass tests: reading G-buffers in every layout renderers write.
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
#include <comicpass/gbuffer_reader.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

GBuffer read_all(const std::string& path, const MappingOptions& options = {})
{
    GBufferFile file = GBufferFile::open(path);
    AovMapping m = file.map_aovs(options);
    std::vector<Role> roles;
    for (Role r : all_roles())
        if (m.has(r))
            roles.push_back(r);
    return decode(file, m, roles);
}

void expect_same_planes(const GBuffer& a, const GBuffer& b, float tolerance = 0)
{
    ASSERT_EQ(a.data_window(), b.data_window());
    ASSERT_EQ(a.display_window(), b.display_window());
    for (Role r : all_roles()) {
        ASSERT_EQ(a.has(r), b.has(r)) << role_name(r);
        if (!a.has(r))
            continue;
        const auto& pa = a.plane(r).pixels;
        const auto& pb = b.plane(r).pixels;
        ASSERT_EQ(pa.size(), pb.size());
        size_t bad = 0;
        for (size_t i = 0; i < pa.size(); ++i)
            if (!(std::abs(pa[i] - pb[i]) <=
                  tolerance * std::max(1.0f, std::abs(pa[i]))))
                ++bad;
        EXPECT_EQ(bad, 0u) << role_name(r);
    }
}

} // namespace

TEST(GBufferReader, SinglePartAndMultiPartGiveTheSameBuffer)
{
    GBuffer src = render(sphere_scene(), 48, 32);
    write_exr(src, temp_path("single.exr"), {"blender"});
    write_exr(src, temp_path("multi.exr"), {"blender", true});
    GBuffer a = read_all(temp_path("single.exr"));
    GBuffer b = read_all(temp_path("multi.exr"));
    expect_same_planes(a, b);
    expect_same_planes(a, src);
}

TEST(GBufferReader, EveryNamingConventionIsDetected)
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

TEST(GBufferReader, HalfTiledAndUintChannels)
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

TEST(GBufferReader, HalfValuesDecodeExactlyAndSanitised)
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

TEST(GBufferReader, DataAndDisplayWindowsAreKept)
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

TEST(GBufferReader, OnlyRequestedRolesAreDecoded)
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

TEST(GBufferReader, MissingRolesAreListedTogether)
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

TEST(GBufferReader, AovOverrideRebindsARole)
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

TEST(GBufferReader, NonFiniteValuesAreSanitised)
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

TEST(GBufferReader, BlenderTestdataHasEveryRole)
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

TEST(GBufferReader, EveryCompressionDecodesAsOpenExrDoes)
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

TEST(GBufferReader, StdinStyleMemoryReadMatchesFile)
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

TEST(GBufferReader, SlidingWindowRowsMatchTheWholeFrame)
{
    // Scanline and tiled (16x16 tiles): a window of 40 rows sliding by 24,
    // decoding only its new rows, holds exactly the whole frame's values,
    // with the light passes kept as luminance either way.
    GBuffer src = render(sphere_scene(), 37, 101, {3, -5});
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
        GBuffer window = decoder.make_window(40);
        const Region dw = whole.data_window();
        int checked_rows = 0;
        for (int top = dw.ybegin; top < dw.yend; top += 24) {
            const int end = std::min(dw.yend, top + 40);
            const int first_new = window.slide_rows(top, end);
            EXPECT_EQ(first_new,
                      top == dw.ybegin ? top : std::min(end, top + 16));
            decoder.read_rows(window, first_new, end);
            ASSERT_EQ(window.rows_begin(), top);
            ASSERT_EQ(window.rows_end(), end);
            for (Role r : roles)
                for (int y = top; y < end; ++y) {
                    const size_t n =
                        size_t(dw.width()) * size_t(whole.plane(r).channels);
                    ASSERT_EQ(0, std::memcmp(window.at(r, dw.xbegin, y),
                                             whole.at(r, dw.xbegin, y),
                                             n * sizeof(float)))
                        << role_name(r) << " row " << y
                        << (tiled ? " (tiled)" : "");
                }
            checked_rows += end - top;
        }
        EXPECT_GT(checked_rows, dw.height());
    }
}

TEST(GBufferReader, LuminanceChromaReadsAsColour)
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

TEST(GBufferReader, OneLuminanceChannelIsAGreyBeauty)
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

TEST(GBufferReader, RendererDetectedFromTheHeaderThenTheLayers)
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

TEST(GBufferReader, CryptomatteRankZeroIsTheIdBitForBit)
{
    // Cryptomatte's IDs are hashes spread over the whole float range; a
    // clamp to +-1e30 merged 30 of the 249 here. Each matte's rank-0 ID
    // must come through with its exact bits.
    const std::string path =
        COMICPASS_TESTDATA "/external/crypto_multichannel.exr";
    OIIO::ImageBuf raw(path);
    ASSERT_TRUE(raw.read(0, 0, true, OIIO::TypeFloat));
    std::set<uint32_t> distinct;
    for (const char* matte :
         {"crypto_asset", "crypto_material", "crypto_object"}) {
        const std::string channel = std::string(matte) + "00.R";
        GBufferFile file = GBufferFile::open(path);
        const AovMapping m = file.map_aovs({"", {{Role::ObjectId, channel}}});
        const GBuffer gb = decode(file, m, {Role::ObjectId});
        const int c = raw.spec().channelindex(channel);
        ASSERT_GE(c, 0) << channel;
        size_t differ = 0;
        for (int y = 0; y < raw.spec().height; ++y)
            for (int x = 0; x < raw.spec().width; ++x) {
                const float expected = raw.getchannel(x, y, 0, c);
                const float got = *gb.at(Role::ObjectId, x, y);
                uint32_t a, b;
                std::memcpy(&a, &expected, 4);
                std::memcpy(&b, &got, 4);
                differ += a != b;
                distinct.insert(b);
            }
        EXPECT_EQ(differ, 0u) << channel;
    }
    EXPECT_GE(distinct.size(), 249u);
}

TEST(GBufferReader, CryptomatteStandsInForMissingIndexPasses)
{
    GBufferFile arnold = GBufferFile::open(
        COMICPASS_TESTDATA "/external/capi_arnold_three_crypto.exr");
    const AovMapping m = arnold.map_aovs({});
    ASSERT_TRUE(m.has(Role::ObjectId));
    ASSERT_TRUE(m.has(Role::MaterialId));
    EXPECT_EQ(m[Role::ObjectId]->cryptomatte, "crypto_object");
    EXPECT_EQ(arnold.channels()[size_t(m[Role::ObjectId]->channels[0])].name,
              "crypto_object00.R");
    EXPECT_EQ(m[Role::MaterialId]->cryptomatte, "crypto_material");
    EXPECT_TRUE(m.warnings.empty());
    // Stored as half, the hashes are gone: not used, and said so.
    GBufferFile half = GBufferFile::open(
        COMICPASS_TESTDATA
        "/external/capi_karma_cpu_solaris_one_crypto_16bit.exr");
    const AovMapping h = half.map_aovs({});
    EXPECT_FALSE(h.has(Role::ObjectId));
    ASSERT_EQ(h.warnings.size(), 1u);
    EXPECT_NE(h.warnings[0].find("16-bit"), std::string::npos);
    // An index pass, where there is one, wins.
    GBufferFile blender =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/shapes.exr");
    EXPECT_TRUE(blender.map_aovs({})[Role::ObjectId]->cryptomatte.empty());
}

TEST(GBufferReader, BytesInMemoryAreNeverReadPastTheirEnd)
{
    // A fuzzer find: chunk offsets pointing past the end of a file read
    // from memory (stdin) made OIIO 2.4's memory reader copy beyond its
    // buffer. It must be a clear error.
    std::ifstream in(COMICPASS_TESTDATA
                     "/../tests/fuzz/corpus/oiio-memreader-overread.exr",
                     std::ios::binary);
    const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                           std::istreambuf_iterator<char>());
    ASSERT_FALSE(bytes.empty());
    EXPECT_THROW(
        {
            GBufferFile file = GBufferFile::open_memory("<stdin>", bytes);
            const AovMapping m = file.map_aovs({});
            std::vector<Role> roles;
            for (Role r : all_roles())
                if (m.has(r))
                    roles.push_back(r);
            decode(file, m, roles);
        },
        Error);
}

TEST(GBufferReader, DeclaredAttributeSizesAreChecked)
{
    GBuffer src = render(sphere_scene(), 8, 8);
    write_exr(src, temp_path("sizes.exr"), {"blender"});
    std::ifstream in(temp_path("sizes.exr"), std::ios::binary);
    const std::vector<unsigned char> good((std::istreambuf_iterator<char>(in)),
                                          {});
    const char tag[] = "compression\0compression";
    const auto at = std::search(good.begin(), good.end(), tag,
                                tag + sizeof(tag)); // with the final NUL
    ASSERT_NE(at, good.end());
    const size_t size_at = size_t(at - good.begin()) + sizeof(tag);
    // The error opening `bytes` gives, or "opened".
    const auto error_of = [](const std::vector<unsigned char>& bytes) {
        try {
            GBufferFile::open_memory("<stdin>", bytes);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("opened");
    };
    const auto refused_with = [&](int32_t declared) {
        std::vector<unsigned char> bytes = good;
        std::memcpy(&bytes[size_at], &declared, sizeof(declared));
        return error_of(bytes);
    };
    EXPECT_EQ(refused_with(1), "opened");
    // Within the file but not a compression value's size: OpenEXR's C++
    // library would read one byte and go on, its Core library refuses.
    EXPECT_NE(refused_with(3).find(
                  "<stdin>: damaged EXR header: attribute 'compression' "
                  "(compression) declares 3 bytes; expected 1, the size "
                  "of a compression value"),
              std::string::npos);
    // More than the file has: refused before anything is allocated.
    EXPECT_NE(
        refused_with(0x70000000)
            .find("attribute 'compression' (compression) claims 1879048192 "
                  "bytes, but only"),
        std::string::npos);
    // A second dataWindow, shifted: OpenEXR's C++ library takes the last,
    // its Core library the first, so the frame would be decoded shifted.
    std::vector<unsigned char> twice = good;
    const char window[] = "dataWindow\0box2i\0\x10\0\0\0"
                          "\x04\0\0\0\0\0\0\0\x0b\0\0\0\x07\0\0\0";
    twice.insert(twice.begin() + std::ptrdiff_t(size_at - sizeof(tag)), window,
                 window + sizeof(window) - 1);
    const std::string twice_error = error_of(twice);
    EXPECT_NE(twice_error.find("<stdin>: damaged EXR header: part 0 has two "
                               "attributes named 'dataWindow'"),
              std::string::npos)
        << twice_error;
    // A channel list declaring a byte less than it has: the C++ library
    // reads it to its terminator, Core by its size, and the two readings
    // of the attributes after it differ. Refused whatever the difference.
    const char list_tag[] = "channels\0chlist";
    const auto list_at = std::search(good.begin(), good.end(), list_tag,
                                     list_tag + sizeof(list_tag));
    ASSERT_NE(list_at, good.end());
    std::vector<unsigned char> short_list = good;
    unsigned char* list_size =
        &short_list[size_t(list_at - good.begin()) + sizeof(list_tag)];
    int32_t declared = 0;
    std::memcpy(&declared, list_size, sizeof(declared));
    --declared;
    std::memcpy(list_size, &declared, sizeof(declared));
    const std::string short_error = error_of(short_list);
    EXPECT_NE(short_error.find("<stdin>: damaged EXR header: OpenEXR's two "
                               "readers disagree on "),
              std::string::npos)
        << short_error;
}

TEST(GBufferReader, HeaderAttributesAreFoundInAnyCaseAndType)
{
    // Renderers disagree on case (worldToCamera, worldtocamera) and on
    // precision (m44f, m44d); OpenEXR's names are kept (capDate, owner).
    Imf::Header header(4, 2);
    Imath::M44d w2c;
    w2c.setTranslation(Imath::V3d(1.5, -2.0, 3.25));
    header.insert("worldtocamera", Imf::M44dAttribute(w2c));
    header.insert("Owner", Imf::StringAttribute("studio"));
    header.insert("multiView", Imf::StringVectorAttribute({"left", "right"}));
    header.insert("cryptomatte/abc/name", Imf::StringAttribute("CryptoObject"));
    const PartHeader part = PartHeader::from_exr(header);
    const std::optional<Imath::M44f> m = part.metadata.matrix("worldToCamera");
    ASSERT_TRUE(m.has_value());
    EXPECT_FLOAT_EQ((*m)[3][0], 1.5f);
    EXPECT_FLOAT_EQ((*m)[3][2], 3.25f);
    EXPECT_EQ(part.metadata.string("owner"), "studio");
    EXPECT_EQ(part.metadata.string("worldToCamera"), ""); // not a string
    EXPECT_FALSE(part.metadata.matrix("owner").has_value());
    EXPECT_EQ(part.metadata.string_list("multiview"),
              std::vector<std::string>({"left", "right"}));
    EXPECT_FALSE(part.metadata.chromaticities().has_value());
    EXPECT_EQ(part.data_window, Region(0, 4, 0, 2));
}

TEST(GBufferReader, ChannelsComeInOpenImageIOsOrder)
{
    // By layer; within one, colour, alpha and depth first, then the rest by
    // name (as `oiiotool --info -v` lists this file's channels).
    Imf::Header header(2, 2);
    for (const char* name : {"A",         "B",
                             "G",         "R",
                             "Z",         "diffuse.B",
                             "diffuse.G", "diffuse.R",
                             "N.X",       "N.Y",
                             "N.Z",       "AO",
                             "diffuse.A", "diffuse.alpha",
                             "x.Red",     "a-b.R",
                             "a.R",       "P.Z",
                             "P.X",       "c.Y",
                             "c.X",       "d.A",
                             "d.X",       "e.Z",
                             "e.Depth",   "e.AA",
                             "g.real",    "g.Y",
                             "g.A"})
        header.channels().insert(name, Imf::Channel(Imf::HALF));
    std::vector<std::string> names;
    for (const PartHeader::Channel& c : PartHeader::from_exr(header).channels)
        names.push_back(c.name);
    EXPECT_EQ(names, std::vector<std::string>({"R",         "G",
                                               "B",         "A",
                                               "Z",         "AO",
                                               "N.X",       "N.Y",
                                               "N.Z",       "P.X",
                                               "P.Z",       "a-b.R",
                                               "a.R",       "c.X",
                                               "c.Y",       "d.A",
                                               "d.X",       "diffuse.R",
                                               "diffuse.G", "diffuse.B",
                                               "diffuse.A", "diffuse.alpha",
                                               "e.Z",       "e.Depth",
                                               "e.AA",      "g.Y",
                                               "g.real",    "g.A",
                                               "x.Red"}));
}

TEST(GBufferReader, FreedPlaneMemoryIsReusedForTheNextFrame)
{
    // A sequence's frames have planes of the same sizes: a freed block of
    // huge-page size comes back for the next request of its size (no new
    // pages to fault in), not for another size; small ones go to malloc.
    const size_t plane = size_t(1920) * 1080 * 3 * sizeof(float);
    void* first = allocate_pixel_memory(plane);
    std::memset(first, 0x5a, plane);
    free_pixel_memory(first);
    void* other = allocate_pixel_memory(plane * 2);
    EXPECT_NE(other, first);
    void* again = allocate_pixel_memory(plane);
    EXPECT_EQ(again, first);
    free_pixel_memory(again);
    free_pixel_memory(other);
    void* small = allocate_pixel_memory(1000);
    free_pixel_memory(small);
    free_pixel_memory(nullptr);
}

TEST(GBufferReader, ChunkBuffersOfSimilarSizesShareMemory)
{
    // OpenEXR Core frees a pipeline's compressed-chunk buffer and asks for
    // a new one whenever a chunk is larger than the last (1-2 MB for a
    // wide G-buffer): sizes within the same whole number of huge pages get
    // the freed block back, so its pages are not faulted in again.
    const size_t chunk = size_t(1300) << 10;
    void* first = allocate_pixel_memory(chunk);
    std::memset(first, 0x5a, chunk);
    free_pixel_memory(first);
    void* larger = allocate_pixel_memory(chunk + (size_t(500) << 10));
    EXPECT_EQ(larger, first);
    // The same pages, not a fresh mapping at the same address.
    EXPECT_EQ(static_cast<unsigned char*>(larger)[chunk - 1], 0x5a);
    free_pixel_memory(larger);
}
