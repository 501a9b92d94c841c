// comicpass tests: shading that ignores render noise. The head scene under
// a large area light and a bright sky, rendered by Blender at 8 samples
// (testdata/blender/head_noisy.exr) and at 512 (head_clean.exr): the share
// of surface pixels whose comic colour moves by more than 0.1 between the
// noisy frame's comic and the clean frame's, with and without the light
// passes' smoothing (light.denoise).
#include <cmath>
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

std::string head(const std::string& which)
{
    return COMICPASS_TESTDATA + std::string("/blender/head_") + which + ".exr";
}

std::vector<float> read_float(const std::string& path, int& channels)
{
    OIIO::ImageBuf image(path);
    EXPECT_TRUE(image.read(0, 0, true, OIIO::TypeFloat)) << image.geterror();
    channels = image.spec().nchannels;
    std::vector<float> pixels(image.spec().image_pixels() * size_t(channels));
    image.get_pixels(OIIO::ROI::All(), OIIO::TypeFloat, pixels.data());
    return pixels;
}

/// The comic frame of `which` (RGB over white paper, 3 floats a pixel) in
/// the look of `sets`, at the look's pixel sizes.
std::vector<float> comic(const std::string& which, Settings sets,
                         const std::string& tag)
{
    sets.push_back({"size.mode", "pixels"});
    const std::string output =
        testkit::temp_path("light_noise_" + tag + ".exr");
    testkit::render_default_look(head(which), output, sets);
    int channels = 0;
    const std::vector<float> rgba = read_float(output, channels);
    std::vector<float> rgb;
    for (size_t i = 0; i + 3 < rgba.size(); i += size_t(channels))
        for (int c = 0; c < 3; ++c)
            rgb.push_back(rgba[i + size_t(c)] + 1.0f - rgba[i + 3]);
    return rgb;
}

/// Which pixels of the clean frame are surface (its depth finite), read
/// once.
const std::vector<bool>& surface_pixels()
{
    static const std::vector<bool> surface = [] {
        int channels = 0;
        const std::vector<float> gbuffer = read_float(head("clean"), channels);
        const int depth = OIIO::ImageBuf(head("clean"))
                              .spec()
                              .channelindex("ViewLayer.Depth.Z");
        EXPECT_GE(depth, 0);
        std::vector<bool> on;
        for (size_t i = 0; depth >= 0 && i < gbuffer.size();
             i += size_t(channels)) {
            const float z = gbuffer[i + size_t(depth)];
            on.push_back(z > 0 && z < 1e9f);
        }
        return on;
    }();
    return surface;
}

/// Share of the clean frame's surface pixels where `a` and `b` differ by
/// more than 0.1 in a channel.
double changed(const std::vector<float>& a, const std::vector<float>& b)
{
    const std::vector<bool>& on = surface_pixels();
    long surface = 0, moved = 0;
    for (size_t p = 0; p * 3 < a.size() && p < on.size(); ++p) {
        if (!on[p])
            continue;
        ++surface;
        float most = 0;
        for (size_t c = 0; c < 3; ++c)
            most = std::max(most, std::abs(a[p * 3 + c] - b[p * 3 + c]));
        moved += most > 0.1f;
    }
    return double(moved) / double(surface);
}

/// The two looks the limits are for, and a look with the smoothing off.
const std::pair<std::string, Settings> looks[] = {
    {"default", {}}, {"cel", {{"shade.bands", "3"}}}};

Settings unsmoothed(Settings look)
{
    look.push_back({"light.denoise", "0"});
    return look;
}

} // namespace

// The limits: error against the clean frame at most 1.2% for the
// default (hatching) and the cel look; without the smoothing the same
// frames err by 3.3% and 1.8%.
TEST(LightNoise, SmoothedLightErrsLittleAgainstTheCleanFrame)
{
    for (const auto& [name, look] : looks) {
        const Settings raw = unsmoothed(look);
        const std::vector<float> clean = comic("clean", raw, name + "_clean");
        const double without =
            changed(comic("noisy", raw, name + "_raw"), clean);
        const double with =
            changed(comic("noisy", look, name + "_smoothed"), clean);
        EXPECT_LE(with, 0.012) << name;
        EXPECT_LT(with, 0.5 * without)
            << name << ": " << without << " -> " << with;
    }
}

// A converged frame measures little noise, and the picture stays as it
// was: what moves is a band edge's pixels that the 512 samples' remaining
// noise had put on the other side (0.3% of the surface in the cel look,
// none in the default).
TEST(LightNoise, CleanFrameUnchanged)
{
    for (const auto& [name, look] : looks)
        EXPECT_LE(changed(comic("clean", unsmoothed(look), name + "_off"),
                          comic("clean", look, name + "_on")),
                  0.005)
            << name;
}
