// comicpass tests: the same look at any resolution, and a comic on a small
// frame. Blender renders the shapes scene at 1280x720 and 640x360, and
// three held-out scenes at 640x360 (the ctest fixture
// tests/blender/render_resolution_frames.sh). With pixel sizes given for a
// reference height, a frame at or above it must match a larger frame's
// comic frame downscaled, as a proxy render is meant to; a frame below it
// holds the sizes too small to draw, and its silhouettes must be inked.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/plan.h>
#include <comicpass/render.h>

#include "synthetic.h"

using namespace comicpass;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

const std::string frames_dir = COMICPASS_RESOLUTION_FRAMES;

/// A comic frame's picture over white paper (luminance) and its masks.
struct Comic {
    int width = 0, height = 0;
    std::vector<float> luminance;
    std::vector<float> outline, shade, dots;
    size_t index(int x, int y) const { return size_t(y) * size_t(width) + x; }
};

std::string frame_path(const std::string& scene, int width)
{
    return frames_dir + "/" + scene + "_" + std::to_string(width) + ".exr";
}

/// The default look (with `sets`, named `tag` in the scratch file) of the
/// frame `input`.
Comic render_file(const std::string& input, const std::string& tag,
                  const Settings& sets)
{
    const std::string output = testkit::temp_path(
        "resolution_" + std::filesystem::path(input).stem().string() + "_" +
        tag + ".exr");
    testkit::render_default_look(input, output, sets, true);

    OIIO::ImageBuf out(output);
    EXPECT_TRUE(out.read(0, 0, true, OIIO::TypeFloat)) << out.geterror();
    const OIIO::ImageSpec& spec = out.spec();
    Comic comic;
    comic.width = spec.width;
    comic.height = spec.height;
    const size_t n = size_t(spec.width) * size_t(spec.height);
    std::vector<float> pixels(n * size_t(spec.nchannels));
    out.get_pixels(OIIO::ROI::All(), OIIO::TypeFloat, pixels.data());
    auto channel = [&](const char* name) {
        const int c = spec.channelindex(name);
        EXPECT_GE(c, 0) << output << " has no " << name;
        std::vector<float> values(n);
        for (size_t i = 0; i < n && c >= 0; ++i)
            values[i] = pixels[i * size_t(spec.nchannels) + size_t(c)];
        return values;
    };
    const std::vector<float> r = channel("R"), g = channel("G"),
                             b = channel("B"), a = channel("A");
    comic.luminance.resize(n);
    for (size_t i = 0; i < n; ++i) // premultiplied, over white
        comic.luminance[i] =
            0.2126f * r[i] + 0.7152f * g[i] + 0.0722f * b[i] + (1 - a[i]);
    comic.outline = channel("masks.outline");
    comic.shade = channel("masks.shade");
    comic.dots = channel("masks.dots");
    return comic;
}

/// The default look of the shapes frame `width` px wide.
Comic render(int width, const std::string& tag = "default",
             const Settings& sets = {})
{
    return render_file(frame_path("shapes", width), tag, sets);
}

/// `frame`'s line alpha > 0.5 against the Freestyle line pass of `input`,
/// within 2 px (as bench/comicpass_score_lines scores it).
testkit::LineScore silhouettes_inked(const Comic& frame,
                                     const std::string& input)
{
    OIIO::ImageBuf truth(input);
    const int c = truth.spec().channelindex("ViewLayer.Freestyle.A");
    EXPECT_GE(c, 0) << input << " has no Freestyle pass";
    std::vector<bool> lines(frame.outline.size()), drawn(lines.size());
    for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < frame.width; ++x) {
            lines[frame.index(x, y)] = frame.outline[frame.index(x, y)] > 0.5f;
            drawn[frame.index(x, y)] =
                c >= 0 && truth.getchannel(x, y, 0, c) > 0.25f;
        }
    return testkit::score_lines(lines, drawn, frame.width, frame.height, 2);
}

/// `full` box-filtered to half its size (2x2 means).
Comic downscaled(const Comic& full)
{
    Comic half;
    half.width = full.width / 2;
    half.height = full.height / 2;
    auto down = [&](const std::vector<float>& plane) {
        std::vector<float> out(size_t(half.width) * size_t(half.height));
        for (int y = 0; y < half.height; ++y)
            for (int x = 0; x < half.width; ++x)
                out[half.index(x, y)] =
                    0.25f * (plane[full.index(2 * x, 2 * y)] +
                             plane[full.index(2 * x + 1, 2 * y)] +
                             plane[full.index(2 * x, 2 * y + 1)] +
                             plane[full.index(2 * x + 1, 2 * y + 1)]);
        return out;
    };
    half.luminance = down(full.luminance);
    half.outline = down(full.outline);
    half.shade = down(full.shade);
    half.dots = down(full.dots);
    return half;
}

double sum(const std::vector<float>& v)
{
    double s = 0;
    for (float x : v)
        s += x;
    return s;
}

double mean_absolute_difference(const std::vector<float>& a,
                                const std::vector<float>& b)
{
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i)
        s += std::abs(double(a[i]) - double(b[i]));
    return s / double(a.size());
}

/// How the proxy compares with the downscaled full frame.
struct Match {
    double luminance_mad, outline_ratio, shade_ratio, dots_ratio;
    /// Mean absolute difference of the hatching ink: low only where the
    /// lines fall on the same places, at the same pitch.
    double shade_mad;
    testkit::LineScore lines;
};

Match compare(const Comic& proxy, const Comic& full_down, const char* what)
{
    EXPECT_EQ(proxy.width, full_down.width);
    EXPECT_EQ(proxy.height, full_down.height);
    // A line pixel carries a quarter of a pixel's ink or more (a 1 px line
    // of the full frame is half a proxy pixel wide; the thinnest, far lines
    // of the proxy are a third of a pixel).
    constexpr float line_on = 0.25f;
    std::vector<bool> proxy_lines(proxy.outline.size()),
        full_lines(proxy.outline.size());
    for (size_t i = 0; i < proxy.outline.size(); ++i) {
        proxy_lines[i] = proxy.outline[i] > line_on;
        full_lines[i] = full_down.outline[i] > line_on;
    }
    Match m{mean_absolute_difference(proxy.luminance, full_down.luminance),
            sum(proxy.outline) / sum(full_down.outline),
            sum(proxy.shade) / sum(full_down.shade),
            sum(proxy.dots) / sum(full_down.dots),
            mean_absolute_difference(proxy.shade, full_down.shade),
            testkit::score_lines(proxy_lines, full_lines, proxy.width,
                                 proxy.height, 1)};
    std::printf("%s: luminance MAD %.4f, ink ratio outline %.3f shade %.3f "
                "dots %.3f, hatching MAD %.4f, lines precision %.4f recall "
                "%.4f at 1 px (%zu / "
                "%zu px)\n",
                what, m.luminance_mad, m.outline_ratio, m.shade_ratio,
                m.dots_ratio, m.shade_mad, m.lines.precision, m.lines.recall,
                m.lines.line_pixels, m.lines.truth_pixels);
    return m;
}

/// A frame against the larger frame downscaled: the issue's figures, a
/// luminance MAD of 0.03 at most, line and hatching ink within 15 %, and
/// line precision and recall of 0.95.
void expect_downscaled_match(const Match& m)
{
    EXPECT_LE(m.luminance_mad, 0.03);
    EXPECT_GE(m.outline_ratio, 0.85);
    EXPECT_LE(m.outline_ratio, 1.15);
    EXPECT_GE(m.shade_ratio, 0.85);
    EXPECT_LE(m.shade_ratio, 1.15);
    EXPECT_GE(m.lines.precision, 0.95);
    EXPECT_GE(m.lines.recall, 0.95);
}

bool have_frames()
{
    return std::filesystem::exists(frame_path("shapes", 1280)) &&
           std::filesystem::exists(frame_path("shapes", 640));
}

} // namespace

TEST(Resolution, ProxyMatchesTheFullFrameDownscaled)
{
    if (!have_frames())
        GTEST_SKIP() << "no Blender renders in " << frames_dir
                     << " (tests/blender/render_resolution_frames.sh)";
    // With the reference at 360 lines both frames are at or above it, as
    // a 1920x1080 frame and its 3840x2160 original are with the default
    // 1080: the proxy draws every size at the reference, the full frame at
    // twice it (Resolution.FourKMatchesTheFrameAt1080 on the real pair).
    const Settings at_360 = {{"size.reference_height", "360"}};
    const Match m =
        compare(render(640, "reference_360", at_360),
                downscaled(render(1280, "reference_360", at_360)),
                "640 vs 1280 downscaled, size.reference_height=360");
    expect_downscaled_match(m);
}

TEST(Resolution, FourKMatchesTheFrameAt1080)
{
    if (!std::filesystem::exists(frame_path("shapes", 3840)))
        GTEST_SKIP() << "no 3840x2160 render in " << frames_dir
                     << " (COMICPASS_RESOLUTION_4K=1 "
                        "tests/blender/render_resolution_frames.sh)";
    const Match m = compare(render(1920), downscaled(render(3840)),
                            "1920 vs 3840 downscaled, the defaults");
    expect_downscaled_match(m);
}

TEST(Resolution, ASmallFrameHoldsWhatIsTooSmallToDraw)
{
    if (!have_frames())
        GTEST_SKIP() << "no Blender renders in " << frames_dir;
    // At the default 1080-line reference a 360-line frame would draw 2 px
    // lines 0.67 px wide and 6 px hatching at a 2 px period: it holds them
    // at a pixel and 3 px, so it carries more ink than the full frame
    // downscaled, and a line that is there is opaque.
    const Comic proxy = render(640);
    const Match m = compare(proxy, downscaled(render(1280)),
                            "640 vs 1280 downscaled, the defaults");
    EXPECT_GT(m.outline_ratio, 1.2);
    const testkit::LineScore inked =
        silhouettes_inked(proxy, frame_path("shapes", 640));
    EXPECT_GE(inked.precision, 0.90);
    EXPECT_GE(inked.recall, 0.90);
    // As given at size.mode=pixels: held sizes are drawn sizes, no more.
    const Comic pixels = render(640, "pixels_held",
                                {{"size.mode", "pixels"},
                                 {"outline.radius", "1"},
                                 {"outline.min_radius", "1"},
                                 {"shade.pitch", "3"}});
    EXPECT_EQ(proxy.outline, pixels.outline);
    EXPECT_EQ(proxy.shade, pixels.shade);
}

TEST(Resolution, SilhouettesAreInkedOnSmallHeldOutFrames)
{
    if (!have_frames())
        GTEST_SKIP() << "no Blender renders in " << frames_dir;
    // Scenes the held sizes were not chosen on, at 320x180 (testdata) and
    // 640x360 (rendered by the fixture): the defaults ink Freestyle's
    // silhouettes, at alpha > 0.5 within 2 px.
    for (const std::string scene : {"crowd", "interior", "railing"})
        for (const std::string& input :
             {std::string(COMICPASS_TESTDATA "/blender/") + scene + ".exr",
              frame_path(scene, 640)}) {
            const Comic comic = render_file(input, "default", {});
            const testkit::LineScore s = silhouettes_inked(comic, input);
            std::printf("%s (%dx%d): precision %.4f recall %.4f at 2 px\n",
                        input.c_str(), comic.width, comic.height, s.precision,
                        s.recall);
            EXPECT_GE(s.precision, 0.90) << input;
            EXPECT_GE(s.recall, 0.90) << input;
        }
}

TEST(Resolution, PixelSizesAreTheSameAtAnyResolution)
{
    if (!have_frames())
        GTEST_SKIP() << "no Blender renders in " << frames_dir;
    // The explicit choice of absolute sizes: lines keep their pixel width,
    // so the downscaled full frame has about half the proxy's line ink, and
    // the hatching keeps its pixel pitch, so it lies elsewhere than the
    // downscaled full frame's.
    const Settings pixels = {{"size.mode", "pixels"}};
    const Settings at_360 = {{"size.reference_height", "360"}};
    const Match m = compare(render(640, "pixels", pixels),
                            downscaled(render(1280, "pixels", pixels)),
                            "640 vs 1280 downscaled, size.mode=pixels");
    const Match scaled =
        compare(render(640, "reference_360", at_360),
                downscaled(render(1280, "reference_360", at_360)),
                "640 vs 1280 downscaled, size.reference_height=360");
    EXPECT_GT(m.outline_ratio, 1.6);
    EXPECT_GT(m.shade_mad, 1.5 * scaled.shade_mad);
}

TEST(Resolution, TheReferenceHeightIsWherePixelSizesAreAsGiven)
{
    if (!have_frames())
        GTEST_SKIP() << "no Blender renders in " << frames_dir;
    // A 720-line frame with the reference at 720 lines is the frame at
    // pixel sizes, bit for bit.
    const Comic at_reference =
        render(1280, "reference_720", {{"size.reference_height", "720"}});
    const Comic pixels = render(1280, "pixels", {{"size.mode", "pixels"}});
    EXPECT_EQ(at_reference.luminance, pixels.luminance);
    EXPECT_EQ(at_reference.outline, pixels.outline);
}
