// comicpass tests: per-object looks chosen by Cryptomatte name, laid over
// a Blender frame with object, material and asset mattes
// (testdata/blender/shapes_crypto.exr).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sys/stat.h>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/error.h>
#include <comicpass/object_looks.h>
#include <comicpass/plan.h>
#include <comicpass/render.h>

#include "gbuffer/gbuffer_file.h"
#include "pipeline/object_look_mix.h"

using namespace comicpass;

namespace {

const std::string shapes_crypto =
    COMICPASS_TESTDATA "/blender/shapes_crypto.exr";

std::string scratch(const std::string& name)
{
    const auto dir = std::filesystem::temp_directory_path() / "comicpass_looks";
    std::filesystem::create_directories(dir);
    return (dir / name).string();
}

struct RenderChoices {
    std::vector<ObjectLook> looks;
    StripMode strips = StripMode::Never;
    int threads = 2;
    bool keep_layers = false;
};

// The default look at pixel sizes, with `run`'s object looks, as a float EXR
// with masks, read back whole.
OIIO::ImageBuf render(const std::string& name, const RenderChoices& run)
{
    ParamSet params(all_param_defs());
    // The 180-line frame at the look's pixel sizes: lines solid enough for
    // their colour to be checked.
    params.set("size.mode", "pixels", "test");
    const std::vector<std::string> passes = Plan::default_passes();
    const Plan plan(passes, params);
    const WarningList warnings;
    RenderSettings settings;
    settings.plan = &plan;
    settings.params = &params;
    settings.object_looks = run.looks;
    settings.warnings = &warnings;
    settings.threads = run.threads;
    settings.strips = run.strips;
    settings.strip_rows = 16;
    settings.output.data_type = SampleType::Float;
    settings.output.masks = true;
    settings.output.keep_layers = run.keep_layers;
    const std::string path = scratch(name + ".exr");
    render_frame(settings, default_color_management(),
                 {1, shapes_crypto, path});
    OIIO::ImageBuf out(path);
    EXPECT_TRUE(out.read(0, 0, true, OIIO::TypeFloat)) << out.geterror();
    return out;
}

std::vector<ObjectLook>
looks_from(const std::vector<std::pair<std::string, std::string>>& settings)
{
    std::vector<ObjectLook> looks;
    for (const auto& [selector, assignment] : settings)
        add_object_setting(looks, parse_object_selector(selector, "test"),
                           assignment, "test");
    return looks;
}

// Each pixel's coverage by the first combination of `looks`.
std::vector<float> coverage_of(const std::vector<ObjectLook>& looks)
{
    GBufferFile file = GBufferFile::open(shapes_crypto);
    const AovMapping mapping = file.map_aovs({});
    const ParamSet params(all_param_defs());
    const Plan plan(Plan::default_passes(), params);
    const WarningList warnings;
    const ObjectLookMix mix(file, mapping, looks, plan, params, warnings);
    EXPECT_EQ(mix.size(), 1u);
    std::vector<PixelVector> weights;
    mix.coverage(0, file.part(0).height(), weights);
    return {weights.at(0).begin(), weights.at(0).end()};
}

// One channel of the input file, by name.
std::vector<float> input_channel(const std::string& channel)
{
    OIIO::ImageBuf in(shapes_crypto);
    EXPECT_TRUE(in.read(0, 0, true, OIIO::TypeFloat));
    const int c = in.spec().channelindex(channel);
    EXPECT_GE(c, 0) << channel;
    std::vector<float> values(size_t(in.spec().width * in.spec().height));
    in.get_pixels(
        OIIO::ROI(0, in.spec().width, 0, in.spec().height, 0, 1, c, c + 1),
        OIIO::TypeFloat, values.data());
    return values;
}

int channel(const OIIO::ImageBuf& buf, const char* name)
{
    const int c = buf.spec().channelindex(name);
    EXPECT_GE(c, 0) << name;
    return c;
}

float at(const OIIO::ImageBuf& buf, size_t pixel, int c)
{
    const int w = buf.spec().width;
    return buf.getchannel(int(pixel) % w, int(pixel) / w, 0, c);
}

// Whether every channel of two pixels has the same bits.
bool same_pixel(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, size_t pixel)
{
    for (int c = 0; c < a.spec().nchannels; ++c) {
        const float x = at(a, pixel, c), y = at(b, pixel, c);
        if (std::memcmp(&x, &y, sizeof x) != 0)
            return false;
    }
    return true;
}

} // namespace

// A matte's coverage read as the frame is decoded (the decoder's rows,
// four pixels at a time for a look with few IDs) is the coverage read
// from the file a pixel at a time, bit for bit: one look on one object,
// one on four, and two overlapping looks on two mattes.
TEST(ObjectLooks, CoverageDecodedWithTheFrameIsTheFilesBitForBit)
{
    GBufferFile file = GBufferFile::open(shapes_crypto);
    const AovMapping mapping = file.map_aovs({});
    const ParamSet params(all_param_defs());
    const Plan plan(Plan::default_passes(), params);
    const WarningList warnings;
    for (const auto& settings :
         std::vector<std::vector<std::pair<std::string, std::string>>>{
             {{"object:ring", "outline.ink_color=1,0,0"}},
             {{"object:pole.*", "outline.radius=4"}},
             {{"object:ring", "shade.bands=3"},
              {"material:blue", "outline.radius=4"}}}) {
        const ObjectLookMix mix(file, mapping, looks_from(settings), plan,
                                params, warnings);
        ASSERT_GE(mix.size(), 1u);
        const GBuffer gb =
            file.decoder(mapping, {{Role::Alpha, Storage::Float}}, {},
                         mix.matte_channels())
                .read_all();
        const int height = file.part(0).height();
        std::vector<PixelVector> from_file, decoded;
        mix.coverage(0, height, from_file);
        mix.coverage(0, height, decoded, &gb);
        ASSERT_EQ(from_file.size(), decoded.size());
        size_t covered = 0;
        for (size_t v = 0; v < decoded.size(); ++v) {
            ASSERT_EQ(from_file[v].size(), decoded[v].size());
            EXPECT_EQ(std::memcmp(from_file[v].data(), decoded[v].data(),
                                  decoded[v].size() * sizeof(float)),
                      0)
                << settings[0].first << ", variant " << v;
            covered +=
                size_t(std::count_if(decoded[v].begin(), decoded[v].end(),
                                     [](float w) { return w > 0; }));
        }
        EXPECT_GT(covered, 100u) << settings[0].first;
    }
}

TEST(ObjectLooks, CoverageFollowsTheObject)
{
    // The ring is object index 4 in the index pass, which Blender does not
    // filter: inside it (all 3x3 neighbours 4) its Cryptomatte coverage is
    // full, away from it (no 4 within 2 pixels: the pixel filter is 1.5
    // pixels wide) it is zero.
    const std::vector<float> w =
        coverage_of(looks_from({{"object:ring", "outline.ink_color="
                                                "1,0,0"}}));
    const std::vector<float> index = input_channel("ViewLayer.IndexOB.X");
    const int width = 320, height = 180;
    ASSERT_EQ(w.size(), size_t(width * height));
    size_t inside = 0, outside = 0, ring = 0;
    double total = 0;
    for (int y = 1; y + 1 < height; ++y)
        for (int x = 1; x + 1 < width; ++x) {
            int near = 0, around = 0;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) {
                    const int xx = std::clamp(x + dx, 0, width - 1),
                              yy = std::clamp(y + dy, 0, height - 1);
                    const bool is_ring = index[size_t(yy * width + xx)] == 4.0f;
                    around += is_ring;
                    near += is_ring && std::abs(dx) <= 1 && std::abs(dy) <= 1;
                }
            const float c = w[size_t(y * width + x)];
            total += c;
            ring += index[size_t(y * width + x)] == 4.0f;
            if (near == 9) {
                EXPECT_GE(c, 0.99f) << x << "," << y;
                ++inside;
            } else if (around == 0) {
                EXPECT_EQ(c, 0.0f) << x << "," << y;
                ++outside;
            }
        }
    EXPECT_GT(inside, 500u);
    EXPECT_GT(outside, 40000u);
    EXPECT_NEAR(total, double(ring), 0.1 * double(ring));
}

TEST(ObjectLooks, RedOutlineOnOneObjectOnly)
{
    const OIIO::ImageBuf base = render("base", {});
    const OIIO::ImageBuf red = render(
        "red_ring", {looks_from({{"object:ring", "outline.ink_color=1,0,0"}})});
    const std::vector<float> w =
        coverage_of(looks_from({{"object:ring", "outline.ink_color=1,0,0"}}));
    const int outline = channel(red, "masks.outline");
    size_t changed = 0, red_ink = 0, ink = 0;
    for (size_t i = 0; i < w.size(); ++i) {
        const bool same = same_pixel(base, red, i);
        if (w[i] == 0.0f) {
            // Every pixel the ring does not cover keeps its bits.
            ASSERT_TRUE(same) << "pixel " << i;
            continue;
        }
        changed += !same;
        if (w[i] >= 0.99f && at(red, i, outline) >= 0.9f) {
            ++ink;
            red_ink += at(red, i, 0) > 4 * at(red, i, 1) &&
                       at(red, i, 0) > 4 * at(red, i, 2);
        }
    }
    EXPECT_GT(changed, 60u);
    EXPECT_GT(ink, 30u);
    EXPECT_GE(double(red_ink), 0.95 * double(ink));
}

TEST(ObjectLooks, PassesAndParametersByMaterial)
{
    // No hatching on the blue material (the box): where the box is fully
    // covered its shade mask is 0; in the run's look it hatches there.
    const OIIO::ImageBuf base = render("base_material", {});
    const std::vector<ObjectLook> looks =
        looks_from({{"material:blue", "passes=flat,dots,outline"}});
    const OIIO::ImageBuf plain = render("plain_box", {looks});
    const std::vector<float> w = coverage_of(looks);
    const int shade = channel(base, "masks.shade");
    size_t box = 0, hatched_before = 0, hatched_after = 0;
    for (size_t i = 0; i < w.size(); ++i) {
        if (w[i] < 1.0f)
            continue;
        ++box;
        hatched_before += at(base, i, shade) > 0.0f;
        hatched_after += at(plain, i, shade) > 0.0f;
    }
    EXPECT_GT(box, 2000u);
    EXPECT_GT(hatched_before, 80u);
    EXPECT_EQ(hatched_after, 0u);
}

TEST(ObjectLooks, SameFrameStreamedOrWholeOnAnyThreads)
{
    // Coverage is read strip by strip when streaming: the frame must not
    // depend on it, nor on the thread count.
    const std::vector<ObjectLook> looks =
        looks_from({{"object:ring", "outline.ink_color=1,0,0"},
                    {"material:blue", "passes=flat,outline"},
                    {"object:b*", "shade.density=20"}});
    const OIIO::ImageBuf whole = render("whole", {looks});
    const OIIO::ImageBuf streamed =
        render("streamed", {looks, StripMode::Always, 1});
    for (size_t i = 0; i < size_t(320 * 180); ++i)
        ASSERT_TRUE(same_pixel(whole, streamed, i)) << "pixel " << i;
}

TEST(ObjectLooks, LookFileAndCommandLineAgree)
{
    ParamSet params(all_param_defs());
    std::vector<std::string> passes;
    std::vector<ObjectLook> from_file;
    apply_look_text(
        "[[objects]]\nmatch = \"ring\"\noutline.ink_color = [1, 0, 0]\n"
        "outline.radius = 3\n",
        "look.toml", params, &passes, &from_file);
    const OIIO::ImageBuf a = render("from_file", {from_file});
    const OIIO::ImageBuf b = render(
        "from_cli", {looks_from({{"object:ring", "outline.ink_color=1,0,0"},
                                 {"object:ring", "outline.radius=3"}})});
    for (size_t i = 0; i < size_t(320 * 180); ++i)
        ASSERT_TRUE(same_pixel(a, b, i)) << "pixel " << i;
}

TEST(ObjectLooks, KeepLayersCarriesCryptomattesUntouched)
{
    // Downstream, a compositor picks mattes from the comic frame: every
    // Cryptomatte channel and attribute must arrive as the renderer wrote
    // it, object looks or not.
    RenderChoices run{looks_from({{"object:ring", "outline.ink_color=1,0,0"}})};
    run.keep_layers = true;
    const OIIO::ImageBuf out = render("kept", run);
    OIIO::ImageBuf in(shapes_crypto);
    ASSERT_TRUE(in.read(0, 0, true, OIIO::TypeFloat));
    size_t channels = 0, attributes = 0;
    for (int c = 0; c < in.spec().nchannels; ++c) {
        const std::string& name = in.spec().channel_name(c);
        if (name.find("Crypto") == std::string::npos)
            continue;
        const int k = channel(out, name.c_str());
        ASSERT_GE(k, 0);
        for (size_t i = 0; i < size_t(320 * 180); ++i) {
            const float a = at(in, i, c), b = at(out, i, k);
            ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << name << " " << i;
        }
        ++channels;
    }
    for (const OIIO::ParamValue& p : in.spec().extra_attribs) {
        if (p.name().string().rfind("cryptomatte/", 0) != 0)
            continue;
        EXPECT_EQ(out.spec().get_string_attribute(p.name()), p.get_string())
            << p.name();
        ++attributes;
    }
    EXPECT_EQ(channels, 36u); // 3 mattes x 3 rank layers x RGBA
    EXPECT_EQ(attributes, 12u);
}
