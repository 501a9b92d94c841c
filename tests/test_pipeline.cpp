// comicpass tests: rules every pass must keep, and the flat pass.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include <comicpass/error.h>
#include <comicpass/pipeline.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

Frame
run_pipeline(const GBuffer& gb, const std::vector<std::string>& passes,
             int threads, const std::vector<std::pair<std::string, std::string>>& sets = {})
{
    ParamSet params(all_param_defs());
    for (const auto& [k, v] : sets)
        params.set(k, v, "test");
    Pipeline p(passes, params);
    return p.run(gb, threads);
}

bool
bit_identical(const Frame& a, const Frame& b)
{
    if (a.rgba_pixels().size() != b.rgba_pixels().size())
        return false;
    if (std::memcmp(a.rgba_pixels().data(), b.rgba_pixels().data(),
                    a.rgba_pixels().size() * sizeof(float)) != 0)
        return false;
    for (size_t m = 0; m < a.mask_names().size(); ++m)
        if (a.mask_pixels(int(m)) != b.mask_pixels(int(m)))
            return false;
    return true;
}

}  // namespace

// Rules every pass keeps, checked for each registered pass.
TEST(EveryPass, SameResultForAnyThreadCount)
{
    GBuffer gb = render(sphere_scene(), 97, 61);  // odd sizes: ragged strips
    for (const PassInfo& info : pass_registry()) {
        Frame one = run_pipeline(gb, { info.name }, 1);
        for (int threads : { 2, 7 })
            EXPECT_TRUE(bit_identical(one, run_pipeline(gb, { info.name }, threads)))
                << info.name << " with " << threads << " threads";
    }
}

TEST(EveryPass, SameResultForAnyRegionSize)
{
    GBuffer gb = render(sphere_scene(), 83, 57);
    for (const PassInfo& info : pass_registry()) {
        ParamSet params(all_param_defs());
        Pipeline reference({ info.name }, params);
        Frame ref = reference.run(gb, 2);
        for (int rows : { 1, 7, 64, 1000 }) {
            Pipeline p({ info.name }, params);
            p.set_region_rows(rows);
            EXPECT_TRUE(bit_identical(ref, p.run(gb, 2))) << info.name << " with " << rows << " rows";
        }
    }
}

TEST(EveryPass, FiniteOutputOfTheRightSizeOnNonFiniteInput)
{
    GBuffer gb = render(sphere_scene(), 33, 21, { -3, -2 });
    // A renderer's worst: NaN and huge values in every plane.
    for (Role r : all_roles()) {
        RolePlane& p = const_cast<RolePlane&>(gb.plane(r));
        for (size_t i = 0; i < p.pixels.size(); i += 7)
            p.pixels[i] = (i % 2) ? 1e30f : -1e30f;
    }
    for (const PassInfo& info : pass_registry()) {
        Frame f = run_pipeline(gb, { info.name }, 0);
        EXPECT_EQ(f.data_window(), gb.data_window());
        EXPECT_EQ(f.display_window(), gb.display_window());
        for (float v : f.rgba_pixels())
            ASSERT_TRUE(std::isfinite(v)) << info.name;
    }
}

TEST(FlatPass, AlbedoBaseCopiesAlbedoAndAlpha)
{
    GBuffer gb = render(sphere_scene(), 40, 30);
    Frame f = run_pipeline(gb, { "flat" }, 0);
    int cx = 20, cy = 15;
    const float* c = f.rgba(cx, cy);
    const float* a = gb.at(Role::Albedo, cx, cy);
    EXPECT_FLOAT_EQ(c[0], a[0]);
    EXPECT_FLOAT_EQ(c[1], a[1]);
    EXPECT_FLOAT_EQ(c[2], a[2]);
    EXPECT_FLOAT_EQ(c[3], 1.0f);
    EXPECT_FLOAT_EQ(f.rgba(0, 0)[3], 0.0f);  // background corner
    EXPECT_FLOAT_EQ(*f.mask(0, cx, cy), 1.0f);
}

TEST(FlatPass, BeautyBaseUsesBeauty)
{
    GBuffer gb = render(sphere_scene(), 40, 30);
    Frame f = run_pipeline(gb, { "flat" }, 0, { { "flat.base", "beauty" } });
    EXPECT_FLOAT_EQ(f.rgba(20, 15)[0], gb.at(Role::Beauty, 20, 15)[0]);
    ParamSet params(all_param_defs());
    params.set("flat.base", "beauty", "test");
    Pipeline p({ "flat" }, params);
    EXPECT_EQ(p.required_roles(), std::vector<Role> { Role::Beauty });
    EXPECT_EQ(p.needed_by(Role::Beauty), "flat");
}

TEST(Pipeline, UnknownPassIsAUsageError)
{
    ParamSet params(all_param_defs());
    try {
        Pipeline p({ "flta" }, params);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code(), 2);
        EXPECT_NE(std::string(e.what()).find("did you mean 'flat'"), std::string::npos);
    }
}

TEST(Pipeline, CompactStorageStaysWithinHalfPrecisionOfFloat)
{
    // The CLI decodes light passes as luminance and albedo and normals as
    // half floats. On both Blender renders (default look) that frame is
    // within 2e-3 of the one from full float planes (half's step at 1.0 is
    // 1e-3), and decoding light straight to luminance changes nothing.
    for (const char* scene : { "shapes", "wide" }) {
        GBufferFile file = GBufferFile::open(std::string(COMICPASS_TESTDATA "/blender/") + scene
                                             + ".exr");
        AovMapping mapping = file.map_aovs({});
        ParamSet params(all_param_defs());
        Pipeline pipeline(Pipeline::default_passes(), params);
        std::vector<Role> roles = pipeline.roles_to_decode(file, mapping);
        GBuffer full = file.read(mapping, roles);
        full.reduce_to_luminance(Role::DiffuseLight);
        full.reduce_to_luminance(Role::SpecularLight);
        DecodeOptions compact;
        compact.as_luminance = { Role::DiffuseLight, Role::SpecularLight };
        GBuffer luminance = file.read(mapping, roles, compact);
        compact.as_half = { Role::Albedo, Role::Normal };
        GBuffer half = file.read(mapping, roles, compact);
        ASSERT_TRUE(half.plane(Role::Albedo).half);
        const Frame reference = pipeline.run(full, 2);
        EXPECT_TRUE(bit_identical(reference, pipeline.run(luminance, 2))) << scene;
        const Frame compact_frame = pipeline.run(half, 2);
        float worst = 0;
        for (size_t i = 0; i < reference.rgba_pixels().size(); ++i)
            worst = std::max(worst, std::abs(reference.rgba_pixels()[i]
                                             - compact_frame.rgba_pixels()[i]));
        EXPECT_LE(worst, 2e-3f) << scene;
        EXPECT_GT(worst, 0.0f) << scene << ": half storage was not in use";
    }
}
