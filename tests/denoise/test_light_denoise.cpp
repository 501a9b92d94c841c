// comicpass tests: the light passes' edge-aware smoothing on synthetic
// G-buffers with noise of a known size.
#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "denoise/light_denoise.h"
#include "gbuffer/gbuffer_file.h"

using namespace comicpass;

namespace {

constexpr int width = 96, height = 64;

// The clean light: a gradient on object 1 (left half) and a flat 0.6 on
// object 2 (right half), both facing the camera at depth 5.
float clean_light(int x, int /*y*/)
{
    return x < width / 2 ? 0.2f + 0.1f * float(x) / float(width) : 0.6f;
}

// The G-buffer with the clean light times (1 + relative noise N(0, noise)).
GBuffer noisy_gbuffer(float noise, unsigned seed = 7)
{
    const Region r(0, width, 0, height);
    GBuffer gb(r, r);
    gb.source = "<noisy>";
    gb.allocate(Role::DiffuseLight, 1);
    for (Role role : {Role::Depth, Role::Alpha, Role::ObjectId, Role::Normal})
        gb.allocate(role);
    std::mt19937 rng(seed);
    std::normal_distribution<float> gauss(0.0f, noise);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            *gb.at(Role::DiffuseLight, x, y) =
                clean_light(x, y) * (1.0f + gauss(rng));
            *gb.at(Role::Depth, x, y) = 5.0f;
            *gb.at(Role::Alpha, x, y) = 1.0f;
            *gb.at(Role::ObjectId, x, y) = x < width / 2 ? 1.0f : 2.0f;
            gb.at(Role::Normal, x, y)[2] = 1.0f;
        }
    return gb;
}

// Smooth every row of `gb` in place, as a whole frame is.
LightDenoise smooth_all(GBuffer& gb, float strength = 1.0f, int threads = 0)
{
    LightDenoise denoise(strength, WholeGBufferSurvey(gb));
    if (denoise.on()) {
        denoise.attach(gb);
        denoise.keep_raw(gb, 0, height);
        denoise.smooth(gb, 0, height, threads);
    }
    return denoise;
}

// RMS of the light's relative error against the clean light, over the
// pixels at least `margin` from the frame's edges and the objects' boundary.
double relative_rms(const GBuffer& gb, int margin)
{
    double sum = 0;
    long n = 0;
    for (int y = margin; y < height - margin; ++y)
        for (int x = margin; x < width - margin; ++x) {
            if (std::abs(x - width / 2) < margin)
                continue;
            const double e =
                *gb.at(Role::DiffuseLight, x, y) / clean_light(x, y) - 1.0;
            sum += e * e;
            ++n;
        }
    return std::sqrt(sum / double(n));
}

} // namespace

TEST(LightDenoise, MeasuresTheNoiseOfTheFrame)
{
    for (float noise : {0.03f, 0.1f}) {
        GBuffer gb = noisy_gbuffer(noise);
        LightDenoise denoise(1.0f, WholeGBufferSurvey(gb));
        ASSERT_TRUE(denoise.on());
        EXPECT_NEAR(denoise.noise(Role::DiffuseLight), noise, 0.2f * noise);
        EXPECT_EQ(denoise.noise(Role::SpecularLight), 0.0f);
    }
}

TEST(LightDenoise, RemovesMostOfTheNoise)
{
    GBuffer gb = noisy_gbuffer(0.1f);
    const double before = relative_rms(gb, 8);
    smooth_all(gb);
    const double after = relative_rms(gb, 8);
    EXPECT_NEAR(before, 0.1, 0.01);
    EXPECT_LT(after, before / 4) << before << " -> " << after;
}

TEST(LightDenoise, NeverSmoothsAcrossAnIdEdge)
{
    // The columns either side of the objects' boundary keep their own
    // side's light: the mean of each column within the noise of its mean.
    GBuffer gb = noisy_gbuffer(0.1f);
    smooth_all(gb);
    for (int x : {width / 2 - 1, width / 2}) {
        double mean = 0;
        for (int y = 0; y < height; ++y)
            mean += *gb.at(Role::DiffuseLight, x, y);
        mean /= height;
        EXPECT_NEAR(mean, clean_light(x, 0), 0.02 * clean_light(x, 0)) << x;
    }
}

TEST(LightDenoise, LeavesACleanFrameAsItIs)
{
    // Noise of 0.1% (a converged render): no pixel moves by more than 1%.
    GBuffer gb = noisy_gbuffer(0.001f);
    const GBuffer raw = noisy_gbuffer(0.001f);
    smooth_all(gb);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            ASSERT_NEAR(*gb.at(Role::DiffuseLight, x, y),
                        *raw.at(Role::DiffuseLight, x, y),
                        0.01f * *raw.at(Role::DiffuseLight, x, y))
                << x << "," << y;
}

TEST(LightDenoise, StrengthZeroIsOff)
{
    GBuffer gb = noisy_gbuffer(0.1f);
    EXPECT_FALSE(smooth_all(gb, 0.0f).on());
    const GBuffer raw = noisy_gbuffer(0.1f);
    EXPECT_EQ(gb.plane(Role::DiffuseLight).pixels,
              raw.plane(Role::DiffuseLight).pixels);
}

TEST(LightDenoise, SameBitsInPiecesAndOnAnyThreadCount)
{
    GBuffer whole = noisy_gbuffer(0.1f);
    smooth_all(whole, 1.0f, 1);
    GBuffer threads = noisy_gbuffer(0.1f);
    smooth_all(threads, 1.0f, 2);
    EXPECT_EQ(whole.plane(Role::DiffuseLight).pixels,
              threads.plane(Role::DiffuseLight).pixels);
    // Rows in three calls, as strips are smoothed while a frame streams.
    GBuffer pieces = noisy_gbuffer(0.1f);
    LightDenoise denoise(1.0f, WholeGBufferSurvey(pieces));
    denoise.attach(pieces);
    denoise.keep_raw(pieces, 0, height);
    for (auto [begin, end] :
         {std::pair(0, 13), std::pair(13, 40), std::pair(40, height)})
        denoise.smooth(pieces, begin, end, 2);
    EXPECT_EQ(whole.plane(Role::DiffuseLight).pixels,
              pieces.plane(Role::DiffuseLight).pixels);
}

// Eight pixels at a time (AVX2) the rounds give the bits of four at a time,
// on a noisy Blender frame two tiles wide (both light passes, object and
// normal edges, background); and they do smooth it.
TEST(LightDenoise, SameBitsFourOrEightAtATime)
{
    const std::string path =
        std::string(COMICPASS_TESTDATA) + "/blender/head_noisy.exr";
    // As a run decodes them: the light as luminance, the guides.
    const GBufferFile file = GBufferFile::open(path);
    const AovMapping mapping = file.map_aovs({});
    std::vector<RoleRequest> roles = {
        {Role::DiffuseLight, Storage::Luminance},
        {Role::SpecularLight, Storage::Luminance}};
    for (const RoleUse& use : LightDenoise::guide_roles())
        roles.push_back({use.role, use.storage});
    const auto decoded = [&] {
        return file.decoder(mapping, roles).read_all();
    };
    const auto smoothed = [&](bool eight) {
        GBuffer gb = decoded();
        LightDenoise::eight_lanes() = eight;
        LightDenoise denoise(1.0f, WholeGBufferSurvey(gb));
        EXPECT_TRUE(denoise.on());
        denoise.attach(gb);
        denoise.keep_raw(gb, gb.data_window().ybegin, gb.data_window().yend);
        denoise.smooth(gb, gb.data_window().ybegin, gb.data_window().yend, 2);
        LightDenoise::eight_lanes() = true;
        return gb;
    };
    const GBuffer four = smoothed(false), eight = smoothed(true),
                  raw = decoded();
    for (Role role : {Role::DiffuseLight, Role::SpecularLight}) {
        ASSERT_TRUE(four.has(role));
        EXPECT_EQ(std::memcmp(four.plane(role).pixels.data(),
                              eight.plane(role).pixels.data(),
                              four.plane(role).pixels.size() * sizeof(float)),
                  0)
            << role_name(role);
        EXPECT_NE(four.plane(role).pixels, raw.plane(role).pixels)
            << role_name(role);
    }
}
