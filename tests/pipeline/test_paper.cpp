// comicpass tests: the paper under the comic frame (paper.*): white paper
// where no surface is, by default; transparency kept for compositing but
// never in a format without alpha; the renderer's background; a tiled
// texture from the display window's corner; the data window's surround.
#include <cmath>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/error.h>

#include "synthetic.h"

using namespace comicpass;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

const std::string opaque_film = COMICPASS_TESTDATA "/blender/shapes_opaque.exr";

/// A sphere over an empty (transparent-film) background, 64x48, its data
/// window moved by `origin` within the display window.
std::string sphere_file(const std::string& name, glm::ivec2 origin = {0, 0})
{
    const std::string path = testkit::temp_path(name + ".exr");
    testkit::write_exr(
        testkit::render(testkit::sphere_scene(0.5f), 64, 48, origin), path, {});
    return path;
}

struct Image {
    int width = 0, height = 0, channels = 0;
    std::vector<float> pixels;
    const float* at(int x, int y) const
    {
        return &pixels[(size_t(y) * size_t(width) + size_t(x)) *
                       size_t(channels)];
    }
};

/// `input` rendered at the defaults and `sets` to `output` (its format
/// from its name), read back as floats (R, G, B, A first).
Image render(const std::string& input, const std::string& output,
             const Settings& sets = {})
{
    testkit::render_default_look(input, testkit::temp_path(output), sets,
                                 false);
    OIIO::ImageBuf out(testkit::temp_path(output));
    EXPECT_TRUE(out.read(0, 0, true, OIIO::TypeFloat)) << out.geterror();
    Image image;
    image.width = out.spec().width;
    image.height = out.spec().height;
    image.channels = out.spec().nchannels;
    image.pixels.resize(size_t(image.width) * size_t(image.height) *
                        size_t(image.channels));
    out.get_pixels(OIIO::ROI::All(), OIIO::TypeFloat, image.pixels.data());
    return image;
}

void expect_rgba(const float* p, float r, float g, float b, float a,
                 float tolerance, const char* what)
{
    EXPECT_NEAR(p[0], r, tolerance) << what;
    EXPECT_NEAR(p[1], g, tolerance) << what;
    EXPECT_NEAR(p[2], b, tolerance) << what;
    EXPECT_NEAR(p[3], a, tolerance) << what;
}

/// A PNG of 2x1 texels, white and sRGB 128 grey, for page.texture.
std::string two_texels()
{
    const std::string path = testkit::temp_path("paper_texels.png");
    OIIO::ImageBuf texture(OIIO::ImageSpec(2, 1, 3, OIIO::TypeDesc::UINT8));
    const float white[3] = {1, 1, 1},
                grey[3] = {128 / 255.0f, 128 / 255.0f, 128 / 255.0f};
    texture.setpixel(0, 0, white);
    texture.setpixel(1, 0, grey);
    EXPECT_TRUE(texture.write(path)) << texture.geterror();
    return path;
}

// sRGB 128 in linear light, what the grey texel is in the working space.
const float grey_linear = 0.21586f;

} // namespace

TEST(Paper, TheBackgroundIsWhitePaperAndTheSurfacesKeepTheirBits)
{
    const std::string input = sphere_file("paper_sphere");
    const Image paper = render(input, "paper_default.exr");
    const Image clear = render(input, "paper_transparent.exr",
                               {{"page.background", "transparent"}});
    // A corner is no surface: white paper, opaque; transparent keeps the
    // film's nothing.
    expect_rgba(paper.at(0, 0), 1, 1, 1, 1, 0, "paper corner");
    expect_rgba(clear.at(0, 0), 0, 0, 0, 0, 0, "transparent corner");
    // The sphere's centre is the same either way, bit for bit; every
    // opaque pixel is.
    int opaque = 0;
    for (int y = 0; y < paper.height; ++y)
        for (int x = 0; x < paper.width; ++x) {
            const float* c = clear.at(x, y);
            if (!(c[3] >= 1.0f))
                continue;
            ++opaque;
            for (int k = 0; k < 4; ++k)
                ASSERT_EQ(paper.at(x, y)[k], c[k]) << x << "," << y;
        }
    EXPECT_GT(opaque, 200);
    // Every pixel of the paper frame is opaque: premultiplied over paper.
    for (int y = 0; y < paper.height; ++y)
        for (int x = 0; x < paper.width; ++x)
            ASSERT_EQ(paper.at(x, y)[3], 1.0f) << x << "," << y;
}

TEST(Paper, AFormatWithoutAlphaGetsPaperEvenWhenTransparentIsAsked)
{
    const std::string input = sphere_file("paper_sphere_jpeg");
    for (const char* background : {"paper", "transparent"}) {
        const Image jpeg =
            render(input, "paper.jpg", {{"page.background", background}});
        ASSERT_EQ(jpeg.channels, 3);
        // Never black: 8-bit white, give or take JPEG's rounding.
        for (int c = 0; c < 3; ++c)
            EXPECT_GT(jpeg.at(1, 1)[c], 0.98f) << background;
    }
}

TEST(Paper, AnOpaqueFilmShowsPaperOrItsOwnBackgroundNotABlackAlbedo)
{
    // Blender's default film: alpha 1 everywhere, the sky in the beauty
    // pass, a black albedo where no surface is (the top-left corner).
    OIIO::ImageBuf in(opaque_film);
    float beauty[3];
    for (int c = 0; c < 3; ++c)
        beauty[c] =
            in.getchannel(0, 0, 0,
                          in.spec().channelindex(
                              std::string("ViewLayer.Combined.") + "RGB"[c]));
    ASSERT_GT(beauty[2], 0.01f) << "the sky is not black";
    const Image paper = render(opaque_film, "opaque_paper.exr");
    expect_rgba(paper.at(0, 0), 1, 1, 1, 1, 0, "paper");
    const Image sky = render(opaque_film, "opaque_renderer.exr",
                             {{"page.background", "renderer"}});
    expect_rgba(sky.at(0, 0), beauty[0], beauty[1], beauty[2], 1, 1e-3f,
                "the renderer's background");
    const Image clear = render(opaque_film, "opaque_clear.exr",
                               {{"page.background", "transparent"}});
    expect_rgba(clear.at(0, 0), 0, 0, 0, 0, 0, "transparent");
    // The floor in the bottom row is a surface: the same in all three.
    const int y = paper.height - 1, x = paper.width / 2;
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(paper.at(x, y)[k], clear.at(x, y)[k]);
        EXPECT_EQ(sky.at(x, y)[k], clear.at(x, y)[k]);
    }
}

TEST(Paper, ATextureTilesFromTheCornerAndItsGrainShowsThroughTheInks)
{
    const std::string input = sphere_file("paper_sphere_texture");
    const std::string texture = two_texels();
    const Settings textured = {{"page.texture", texture},
                               {"size.mode", "pixels"}};
    const Image plain = render(input, "texture_none.exr");
    const Image grain = render(input, "texture_grain.exr", textured);
    Settings paper_only = textured;
    paper_only.push_back({"page.grain", "0"});
    const Image bare = render(input, "texture_bare.exr", paper_only);
    // Background: white and grey texels by turns along the row.
    for (int x = 0; x < 4; ++x) {
        const float v = x % 2 ? grey_linear : 1.0f;
        expect_rgba(grain.at(x, 0), v, v, v, 1, 1e-4f, "texel");
        expect_rgba(bare.at(x, 0), v, v, v, 1, 1e-4f, "texel");
    }
    // The sphere's centre: untouched at grain 0, times the texel at 1.
    const int cx = 32, cy = 24;
    for (int dx = 0; dx < 2; ++dx)
        for (int c = 0; c < 3; ++c) {
            const float p = plain.at(cx + dx, cy)[c];
            EXPECT_EQ(bare.at(cx + dx, cy)[c], p);
            EXPECT_NEAR(grain.at(cx + dx, cy)[c],
                        p * ((cx + dx) % 2 ? grey_linear : 1.0f), 1e-5f);
        }
    // A texel of 2 px (size.mode=pixels, page.texel_size=2): pairs,
    // bilinear between the texels in linear light, wrapping around.
    Settings doubled = paper_only;
    doubled.push_back({"page.texel_size", "2"});
    const Image wide = render(input, "texture_wide.exr", doubled);
    const float light = 0.75f + 0.25f * grey_linear,
                dark = 0.25f + 0.75f * grey_linear;
    const float expected[4] = {light, light, dark, dark};
    for (int x = 0; x < 4; ++x)
        EXPECT_NEAR(wide.at(x, 0)[0], expected[x], 1e-4f) << x;
}

TEST(Paper, ADisplayImageShowsPaperAroundItsDataWindow)
{
    // The data window starts at (16, 8): a PNG of the display window gets
    // paper where the render has no pixels, as where it has no surface.
    const std::string input = sphere_file("paper_sphere_window", {16, 8});
    const Image png = render(input, "paper_window.png");
    ASSERT_EQ(png.channels, 4);
    expect_rgba(png.at(2, 2), 1, 1, 1, 1, 0, "outside the data window");
    const Image clear = render(input, "paper_window_clear.png",
                               {{"page.background", "transparent"}});
    expect_rgba(clear.at(2, 2), 0, 0, 0, 0, 0, "outside, transparent");
}

TEST(Paper, ATextureThatIsNoPngIsAnErrorNamingIt)
{
    const std::string input = sphere_file("paper_sphere_bad");
    const std::string missing = testkit::temp_path("no_such_paper.png");
    try {
        render(input, "paper_bad.exr", {{"page.texture", missing}});
        FAIL() << "no error for a missing texture";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(missing + ": no such file"),
                  std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("expected a PNG image"),
                  std::string::npos)
            << e.what();
    }
}
