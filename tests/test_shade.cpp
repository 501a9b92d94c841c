// comicpass tests: the shade (hatching, bands) and dots passes.
#include <cmath>
#include <set>

#include <glm/gtc/type_ptr.hpp>

#include <gtest/gtest.h>

#include <comicpass/camera.h>
#include <comicpass/gbuffer_reader.h>
#include <comicpass/plan.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

/// A flat card filling the frame, UV = pixel / uv_pixels, white albedo,
/// diffuse and specular light given per pixel.
GBuffer
card(int w, int h, float uv_pixels, const std::function<float(int, int)>& diffuse,
     const std::function<float(int, int)>& specular = [](int, int) { return 0.0f; },
     float id = 1)
{
    GBuffer gb(OIIO::ROI(0, w, 0, h), OIIO::ROI(0, w, 0, h));
    gb.source = "<card>";
    for (Role r : { Role::Uv, Role::Depth, Role::Albedo, Role::DiffuseLight,
                    Role::SpecularLight, Role::ObjectId, Role::Alpha, Role::Normal,
                    Role::Position })
        gb.allocate(r);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = size_t(y * w + x);
            auto p = [&](Role r) -> float* {
                return const_cast<float*>(gb.plane(r).pixels.data())
                       + i * size_t(gb.plane(r).channels);
            };
            p(Role::Uv)[0] = (x + 0.5f) / uv_pixels;
            p(Role::Uv)[1] = (y + 0.5f) / uv_pixels;
            p(Role::Depth)[0] = 5.0f;
            for (int c = 0; c < 3; ++c) {
                p(Role::Albedo)[c] = 1.0f;
                p(Role::DiffuseLight)[c] = diffuse(x, y);
                p(Role::SpecularLight)[c] = specular(x, y);
            }
            p(Role::ObjectId)[0] = id;
            p(Role::Alpha)[0] = 1.0f;
            p(Role::Normal)[2] = 1.0f;
            p(Role::Position)[0] = x * 0.01f;
            p(Role::Position)[1] = -y * 0.01f;
        }
    return gb;
}

Frame
run(const GBuffer& gb, const std::vector<std::string>& passes, const Settings& sets)
{
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "test");
    return run_plan(Plan(passes, params), gb, 0);
}

int
mask_index(const Frame& f, const std::string& name)
{
    for (size_t i = 0; i < f.mask_names().size(); ++i)
        if (f.mask_names()[i] == name)
            return int(i);
    return -1;
}

double
mean_mask(const Frame& f, int mask, int x0, int x1, int y0, int y1)
{
    double sum = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            sum += f.mask_pixels(mask)[size_t(y * f.width() + x)];
    return sum / double((x1 - x0) * (y1 - y0));
}

float
paper_width(float I, float threshold, float growth)
{
    float t = std::clamp((I / threshold - 1.0f) / (0.1f - 1.0f), 0.0f, 1.0f);
    return std::pow(t * t * (3 - 2 * t), 1.0f / growth);
}

}  // namespace

TEST(Shade, LitPixelsKeepTheAlbedo)
{
    GBuffer gb = card(64, 64, 64, [](int, int) { return 0.8f; });
    Frame f = run(gb, { "flat", "shade" }, {});
    int m = mask_index(f, "shade");
    for (float v : f.mask_pixels(m))
        ASSERT_EQ(v, 0.0f);
    EXPECT_FLOAT_EQ(f.rgba(10, 10)[0], 1.0f);
}

TEST(Shade, PaperLineWidthFormula)
{
    // Paper settings (uv space, no antialiasing, black lines to full
    // width): the ink fraction over whole periods is the line width.
    for (float I : { 0.0f, 0.05f, 0.12f, 0.2f, 0.3f }) {
        for (float growth : { 1.0f, 2.5f }) {
            GBuffer gb = card(200, 200, 200, [&](int, int) { return I; });
            Frame f = run(gb, { "flat", "shade" },
                          { { "shade.space", "uv" }, { "shade.density", "4" },
                            { "shade.antialias", "false" }, { "shade.max_ink", "1" },
                            { "shade.crosshatch", "false" },
                            { "shade.growth", std::to_string(growth) } });
            double cov = mean_mask(f, mask_index(f, "shade"), 0, 200, 0, 200);
            EXPECT_NEAR(cov, paper_width(I, 0.35f, growth), 0.03) << "I=" << I << " growth=" << growth;
        }
    }
}

TEST(Shade, ToneFallsMonotonicallyAndIsZeroAboveThreshold)
{
    // Intensity ramp across 20 columns of 16 px: 0 .. 0.5.
    GBuffer gb = card(320, 96, 96, [](int x, int) { return float(x / 16) * 0.025f; });
    for (const char* space : { "uv", "screen", "object" }) {
        Frame f = run(gb, { "flat", "shade" }, { { "shade.space", space } });
        int m = mask_index(f, "shade");
        double prev = 2.0;
        for (int band = 0; band < 20; ++band) {
            double cov = mean_mask(f, m, band * 16, band * 16 + 16, 0, 96);
            float I = band * 0.025f;
            if (I > 0.35f)
                EXPECT_EQ(cov, 0.0) << space << " I=" << I;
            EXPECT_LE(cov, prev + 0.02) << space << " I=" << I;
            prev = cov;
        }
    }
}

TEST(Shade, AntialiasedThinLinesKeepTheirTone)
{
    // Thin lines (I just below the threshold) at a sub-pixel width: with
    // antialiasing the mean ink still matches the width.
    const float I = 0.3f;
    GBuffer gb = card(240, 240, 240, [&](int, int) { return I; });
    Settings s = { { "shade.space", "uv" }, { "shade.density", "30" },
                   { "shade.crosshatch", "false" }, { "shade.max_ink", "1" } };
    Frame f = run(gb, { "flat", "shade" }, s);
    int m = mask_index(f, "shade");
    EXPECT_NEAR(mean_mask(f, m, 0, 240, 0, 240), paper_width(I, 0.35f, 1.0f), 0.01);
    size_t partial = 0;
    for (float v : f.mask_pixels(m))
        partial += v > 0.02f && v < 0.98f;
    EXPECT_GT(partial, f.mask_pixels(m).size() / 4);
}

TEST(Shade, UvPatternFollowsTheSurface)
{
    // Shifting the UVs by exactly one period leaves the pattern unchanged.
    GBuffer a = card(100, 80, 100, [](int, int) { return 0.15f; });
    GBuffer b = a;
    RolePlane& uv = b.plane(Role::Uv);
    for (size_t i = 0; i < uv.pixels.size(); i += 2)
        uv.pixels[i] += 1.0f / 20.0f;
    Settings s = { { "shade.space", "uv" }, { "shade.density", "20" } };
    Frame fa = run(a, { "flat", "shade" }, s), fb = run(b, { "flat", "shade" }, s);
    int m = mask_index(fa, "shade");
    for (size_t i = 0; i < fa.mask_pixels(m).size(); ++i)
        ASSERT_NEAR(fa.mask_pixels(m)[i], fb.mask_pixels(m)[i], 1e-4f);
    // And the dot grid too.
    GBuffer sa = card(100, 80, 100, [](int, int) { return 1.0f; }, [](int x, int) { return x / 100.0f; });
    GBuffer sb = sa;
    RolePlane& uv2 = sb.plane(Role::Uv);
    for (size_t i = 1; i < uv2.pixels.size(); i += 2)
        uv2.pixels[i] += 1.0f / 25.0f;
    Settings d = { { "dots.space", "uv" }, { "dots.density", "25" } };
    Frame da = run(sa, { "flat", "dots" }, d), db = run(sb, { "flat", "dots" }, d);
    int dm = mask_index(da, "dots");
    for (size_t i = 0; i < da.mask_pixels(dm).size(); ++i)
        ASSERT_NEAR(da.mask_pixels(dm)[i], db.mask_pixels(dm)[i], 1e-4f);
}

namespace {

// Mean pixel period of the hatching along the centre row of the object
// with id `id`: pixels between rising edges.
double
measured_period(const Frame& f, const GBuffer& gb, int mask, float id)
{
    std::vector<int> rises;
    for (int y = gb.height() / 2 - 3; y <= gb.height() / 2 + 3; ++y)
        for (int x = 1; x < gb.width(); ++x) {
            if (gb.at(Role::ObjectId, x, y)[0] != id || gb.at(Role::ObjectId, x - 1, y)[0] != id)
                continue;
            float a = f.mask_pixels(mask)[size_t(y * gb.width() + x - 1)];
            float b = f.mask_pixels(mask)[size_t(y * gb.width() + x)];
            if (a < 0.5f && b >= 0.5f)
                rises.push_back(y * 10000 + x);
        }
    // Average spacing of consecutive rises on the same row.
    double sum = 0;
    int n = 0;
    for (size_t i = 1; i < rises.size(); ++i)
        if (rises[i] / 10000 == rises[i - 1] / 10000) {
            sum += rises[i] % 10000 - rises[i - 1] % 10000;
            ++n;
        }
    return n ? sum / n : 0;
}

}  // namespace

TEST(Shade, ScreenAndObjectPitchIsTheSameOnSmallAndLargeSpheres)
{
    Scene s;
    s.camera = { { 0, 0, 10 }, { 0, 0, 0 }, 40.0f };
    s.primitives.push_back({ Primitive::Sphere, { -2.2f, 0, 0 }, {}, 0.8f, 0, { 1, 1, 1 }, 1 });
    s.primitives.push_back({ Primitive::Sphere, { 1.6f, 0, 0 }, {}, 2.0f, 0, { 1, 1, 1 }, 2 });
    GBuffer gb = render(s, 400, 240);
    // Constant shadow so only the pattern varies.
    RolePlane& light = gb.plane(Role::DiffuseLight);
    std::fill(light.pixels.begin(), light.pixels.end(), 0.12f);
    for (const char* space : { "screen", "object", "uv" }) {
        Frame f = run(gb, { "flat", "shade" },
                      { { "shade.space", space }, { "shade.crosshatch", "false" },
                        { "shade.density", "30" }, { "shade.pitch", "8" } });
        int m = mask_index(f, "shade");
        double small = measured_period(f, gb, m, 1), large = measured_period(f, gb, m, 2);
        ASSERT_GT(small, 0) << space;
        ASSERT_GT(large, 0) << space;
        if (std::string(space) == "uv")
            EXPECT_GT(large / small, 1.8) << "uv pitch follows the object size";
        else
            EXPECT_NEAR(large / small, 1.0, 0.2) << space;
    }
}

TEST(Shade, CrosshatchDarkensTheDeepestShadow)
{
    GBuffer gb = card(100, 100, 100, [](int, int) { return 0.05f; });
    Frame one = run(gb, { "flat", "shade" }, { { "shade.crosshatch", "false" } });
    Frame two = run(gb, { "flat", "shade" }, { { "shade.crosshatch", "true" } });
    int m = mask_index(one, "shade");
    EXPECT_GT(mean_mask(two, m, 0, 100, 0, 100), mean_mask(one, m, 0, 100, 0, 100) + 0.05);
}

TEST(Shade, BandsGiveNFlatTones)
{
    GBuffer gb = card(300, 10, 100, [](int x, int) { return x / 300.0f; });
    Frame f = run(gb, { "flat", "shade" }, { { "shade.bands", "3" }, { "shade.band_softness", "0" } });
    std::set<int> levels;
    for (int x = 0; x < 300; ++x)
        levels.insert(int(std::lround(f.rgba(x, 5)[0] * 1000)));
    EXPECT_EQ(levels.size(), 3u);
    EXPECT_FLOAT_EQ(f.rgba(0, 5)[0], 0.35f);
    EXPECT_FLOAT_EQ(f.rgba(299, 5)[0], 1.0f);
}

TEST(Shade, DarkenInkUsesTheAlbedo)
{
    GBuffer gb = card(60, 60, 60, [](int, int) { return 0.0f; });
    Frame f = run(gb, { "flat", "shade" },
                  { { "shade.ink_mode", "darken" }, { "shade.darken", "0.5" },
                    { "shade.max_ink", "1" } });
    EXPECT_NEAR(f.rgba(30, 30)[0], 0.5f, 1e-5f);  // full ink: albedo * 0.5
}

TEST(Dots, ToneModeAreaTracksIntensity)
{
    // Specular ramp in 16 columns; target area = gain * (spec - threshold).
    GBuffer gb = card(512, 128, 128, [](int, int) { return 1.0f; },
                      [](int x, int) { return 0.2f + float(x / 32) / 15.0f / 1.5f; });
    Frame f = run(gb, { "flat", "dots" }, { { "dots.space", "screen" }, { "dots.pitch", "8" } });
    int m = mask_index(f, "dots");
    double err = 0;
    for (int band = 0; band < 16; ++band) {
        float target = std::clamp(float(band) / 15.0f, 0.0f, 1.0f);
        err += std::abs(mean_mask(f, m, band * 32, band * 32 + 32, 0, 128) - target);
    }
    EXPECT_LE(err / 16, 0.05);
}

TEST(Dots, DotsAreWholeOrAbsent)
{
    // A highlight with a hard edge through the middle of a row of cells:
    // the paper cuts dots at the edge; read at the cell centre they are
    // whole or absent.
    auto spec = [](int x, int) { return x < 53 ? 1.0f : 0.0f; };
    GBuffer gb = card(100, 40, 100, [](int, int) { return 1.0f; }, spec);
    Settings s = { { "dots.space", "screen" }, { "dots.pitch", "10" }, { "dots.mode", "fixed" },
                   { "dots.radius", "0.4" }, { "dots.antialias", "false" } };
    Frame f = run(gb, { "flat", "dots" }, s);
    int m = mask_index(f, "dots");
    // The cell spanning x = 50..59 has its centre lit (x = 55 is not, but
    // the centre pixel 54/55 decides for the whole cell): every pixel of
    // the cell's dot has the same state.
    for (int cell = 0; cell < 10; ++cell) {
        std::set<float> states;
        for (int y = 0; y < 40; ++y)
            for (int x = cell * 10; x < cell * 10 + 10; ++x) {
                float dx = (x + 0.5f) / 10.0f - (cell + 0.5f), dy = (y + 0.5f) / 10.0f;
                dy -= std::floor(dy) + 0.5f;
                if (std::sqrt(dx * dx + dy * dy) < 0.35f)
                    states.insert(f.mask_pixels(m)[size_t(y * 100 + x)]);
            }
        EXPECT_EQ(states.size(), 1u) << "cell " << cell << " is cut";
    }
    // The paper's behaviour (per-pixel light) would cut cell 5: check the
    // edge really runs through it.
    EXPECT_NE(spec(50, 0), spec(59, 0));
}

TEST(Dots, NoDotsInTheDark)
{
    GBuffer gb = card(64, 64, 64, [](int, int) { return 0.1f; }, [](int, int) { return 1.0f; });
    Frame f = run(gb, { "flat", "dots" }, {});
    for (float v : f.mask_pixels(mask_index(f, "dots")))
        ASSERT_EQ(v, 0.0f);
}

TEST(Halftone, CmykReproducesTone)
{
    for (float grey : { 1.0f, 0.5f, 0.0f }) {
        GBuffer gb = card(160, 160, 160, [](int, int) { return 1.0f; });
        RolePlane& albedo = gb.plane(Role::Albedo);
        // Linear value whose sRGB encoding is `grey`.
        float lin = grey <= 0.04045f ? grey / 12.92f : std::pow((grey + 0.055f) / 1.055f, 2.4f);
        std::fill(albedo.pixels.begin(), albedo.pixels.end(), lin);
        Frame f = run(gb, { "flat", "halftone" }, {});
        // Mean display value over the frame is the grey (K only, GCR 1).
        double sum = 0;
        for (int y = 0; y < 160; ++y)
            for (int x = 0; x < 160; ++x) {
                float v = f.rgba(x, y)[1];
                sum += v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
            }
        EXPECT_NEAR(sum / (160 * 160), grey, 0.06) << grey;
    }
}

TEST(Camera, CentreRecoveredFromBlenderPositionPass)
{
    struct Case {
        const char* file;
        glm::vec3 camera;  // from testdata/blender/render_gbuffers.py
    } cases[] = { { "shapes.exr", { 0.0f, -8.5f, 4.0f } }, { "wide.exr", { 0.0f, -5.0f, 5.0f } } };
    for (const Case& c : cases) {
        GBufferFile file = GBufferFile::open(std::string(COMICPASS_TESTDATA "/blender/") + c.file);
        GBuffer gb = decode(file, file.map_aovs({}), { Role::Position, Role::Depth });
        auto centre = find_camera_centre(WholeFrameSurvey(gb));
        ASSERT_TRUE(centre) << c.file;
        EXPECT_EQ(centre->method, "fit to the position pass");
        // Scene size: the diagonal of the positions' bounding box.
        glm::vec3 lo(1e30f), hi(-1e30f);
        for (size_t i = 0; i < gb.pixel_count(); ++i) {
            if (gb.plane(Role::Depth).pixels[i] > 1e9f)
                continue;
            glm::vec3 p = glm::make_vec3(&gb.plane(Role::Position).pixels[3 * i]);
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        float size = glm::length(hi - lo);
        EXPECT_LT(glm::length(centre->position - c.camera), 0.01f * size)
            << c.file << ": found " << centre->position.x << "," << centre->position.y << ","
            << centre->position.z << " size " << size;
    }
}

TEST(Shade, PhongLightsFromTheNormalPass)
{
    GBuffer gb = render(sphere_scene(1.0f), 80, 60);
    Frame f = run(gb, { "flat", "shade" },
                  { { "shade.light", "phong" }, { "shade.light_dir", "0,0,1" } });
    int m = mask_index(f, "shade");
    // Facing the light: lit; the rim, nearly perpendicular: hatched.
    double rim = 0, centre = 0;
    int rim_n = 0, centre_n = 0;
    for (int y = 0; y < 60; ++y)
        for (int x = 0; x < 80; ++x) {
            if (gb.at(Role::Alpha, x, y)[0] < 0.5f)
                continue;
            float nz = gb.at(Role::Normal, x, y)[2];
            float v = f.mask_pixels(m)[size_t(y * 80 + x)];
            if (nz < 0.3f) {
                rim += v;
                ++rim_n;
            } else if (nz > 0.9f) {
                centre += v;
                ++centre_n;
            }
        }
    ASSERT_GT(rim_n, 0);
    ASSERT_GT(centre_n, 0);
    EXPECT_EQ(centre, 0.0);
    EXPECT_GT(rim / rim_n, 0.02);
}
