// comicpass tests: the plan and the scheduler: rules every pass must keep,
// and what the plan resolves from the passes' declarations.
#include <algorithm>
#include <cmath>
#include <cstring>

#include <OpenImageIO/strutil.h>
#include <gtest/gtest.h>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/object_looks.h>
#include <comicpass/plan.h>
#include <comicpass/warnings.h>

#include "gbuffer/survey.h"
#include "pipeline/prepared_passes.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

bool bit_identical(const Canvas& a, const Canvas& b)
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

} // namespace

// Rules every pass keeps, checked for each registered pass.
TEST(EveryPass, SameResultForAnyThreadCount)
{
    GBuffer gb = render(sphere_scene(), 97, 61); // odd sizes: ragged strips
    for (const PassInfo& info : pass_registry()) {
        Canvas one = run_passes(gb, {info.name}, 1);
        for (int threads : {2, 7})
            EXPECT_TRUE(
                bit_identical(one, run_passes(gb, {info.name}, threads)))
                << info.name << " with " << threads << " threads";
    }
}

TEST(EveryPass, SameResultForAnyRegionShape)
{
    GBuffer gb = render(sphere_scene(), 83, 57);
    for (const PassInfo& info : pass_registry()) {
        const Plan plan({info.name}, ParamSet(all_param_defs()));
        Canvas ref = run_plan(plan, gb, 2, 16, nullptr, 1);
        for (int rows : {1, 7, 64, 1000})
            for (int columns : {1, 3, 83})
                EXPECT_TRUE(bit_identical(
                    ref, run_plan(plan, gb, 2, rows, nullptr, columns)))
                    << info.name << " in regions of " << rows << " rows by "
                    << columns << " columns";
    }
}

TEST(RegionColumns, TwoRegionsAWorkerNoneNarrowerThan128Pixels)
{
    // A 216-row frame's 128-row strip: two bands of 64 rows.
    EXPECT_EQ(region_columns(2, 2, 384), 2);
    EXPECT_EQ(region_columns(2, 16, 1920), 15); // 128 px each
    EXPECT_EQ(region_columns(2, 16, 384), 3);
    EXPECT_EQ(region_columns(8, 2, 1920), 1); // rows enough already
    EXPECT_EQ(region_columns(1, 4, 100), 1);  // narrower than a column
}

// An object look paints only its objects' box (PreparedPasses::run_rows
// with a region): inside it, the pixels a whole run paints.
TEST(EveryPass, AnyBoxPaintsWhatTheWholeFrameDoesThere)
{
    GBuffer gb = render(sphere_scene(), 83, 57);
    const Region box(13, 51, 9, 40);
    for (const PassInfo& info : pass_registry()) {
        const Plan plan({info.name}, ParamSet(all_param_defs()));
        const Canvas whole = run_plan(plan, gb, 2);
        const WarningList ignored;
        PreparedPasses passes = plan.prepare(
            WholeGBufferSurvey(gb), default_color_management(), ignored);
        Canvas part(gb.data_window(), gb.display_window(), plan.pass_names(),
                    true);
        // Outside the box, what was there stays: a marker.
        std::fill(part.rgba_pixels().begin(), part.rgba_pixels().end(), -7.0f);
        passes.run_rows(gb, part, 2, &box);
        size_t differ = 0, kept = 0;
        for (int y = 0; y < 57; ++y)
            for (int x = 0; x < 83; ++x)
                for (int c = 0; c < 4; ++c) {
                    const bool inside = x >= box.xbegin && x < box.xend &&
                                        y >= box.ybegin && y < box.yend;
                    const float a = part.rgba(x, y)[c], b = whole.rgba(x, y)[c];
                    if (inside)
                        differ += std::memcmp(&a, &b, sizeof a) != 0;
                    else
                        kept += a == -7.0f;
                }
        EXPECT_EQ(differ, 0u) << info.name;
        EXPECT_EQ(kept, size_t(83 * 57 - box.npixels()) * 4) << info.name;
    }
}

TEST(EveryPass, FiniteOutputOfTheRightSizeOnNonFiniteInput)
{
    GBuffer gb = render(sphere_scene(), 33, 21, {-3, -2});
    // A renderer's worst: NaN and huge values in every plane.
    for (Role r : all_roles()) {
        RolePlane& p = gb.plane(r);
        for (size_t i = 0; i < p.pixels.size(); i += 7)
            p.pixels[i] = (i % 2) ? 1e30f : -1e30f;
    }
    for (const PassInfo& info : pass_registry()) {
        Canvas f = run_passes(gb, {info.name}, 0);
        EXPECT_EQ(f.data_window(), gb.data_window());
        EXPECT_EQ(f.display_window(), gb.display_window());
        for (float v : f.rgba_pixels())
            ASSERT_TRUE(std::isfinite(v)) << info.name;
    }
}

TEST(Plan, EachFrameHeightGetsItsPlanOnceARun)
{
    ParamSet params(all_param_defs());
    params.set("outline.radius", "3", "test");
    const Plan plan(Plan::default_passes(), params);
    // At the reference height the run's plan serves, with its values.
    const Plan::Sized reference = plan.for_frame_height(1080);
    EXPECT_EQ(reference.plan, &plan);
    EXPECT_EQ(std::get<float>(reference.params->get("outline.radius")), 3.0f);
    // Another height: a plan of its own, the same one every time it is
    // asked for (a sequence's frames share it), scaled for that height.
    const Plan::Sized proxy = plan.for_frame_height(360);
    EXPECT_NE(proxy.plan, &plan);
    EXPECT_EQ(plan.for_frame_height(360).plan, proxy.plan);
    EXPECT_EQ(plan.for_frame_height(360).params, proxy.params);
    EXPECT_FLOAT_EQ(proxy.params->pixel_scale(), 1.0f / 3.0f);
    EXPECT_EQ(proxy.plan->pass_names(), plan.pass_names());
    EXPECT_NE(plan.for_frame_height(720).plan, proxy.plan);
}

TEST(Plan, EachObjectLookGetsItsPlanOnceARun)
{
    const ParamSet params(all_param_defs());
    const Plan plan(Plan::default_passes(), params);
    std::vector<ObjectLook> looks;
    add_object_setting(looks, parse_object_selector("object:ring", "t"),
                       "outline.radius=4", "t");
    add_object_setting(looks, parse_object_selector("object:pole", "t"),
                       "passes=flat,outline", "t");
    const Plan& ring = plan.for_object_looks(params, looks, {0});
    EXPECT_EQ(std::get<float>(ring.params().get("outline.radius")), 4.0f);
    // Asked again, by another frame: the same plan.
    EXPECT_EQ(&plan.for_object_looks(params, looks, {0}), &ring);
    // Another look of the same values (another selector): the same plan.
    std::vector<ObjectLook> same;
    add_object_setting(same, parse_object_selector("material:x", "u"),
                       "outline.radius=4", "u");
    EXPECT_EQ(&plan.for_object_looks(params, same, {0}), &ring);
    // Other passes, other values, or the values of another frame height:
    // a plan of their own.
    const Plan& pole = plan.for_object_looks(params, looks, {1});
    EXPECT_NE(&pole, &ring);
    EXPECT_EQ(pole.pass_names(), (std::vector<std::string>{"flat", "outline"}));
    EXPECT_NE(&plan.for_object_looks(params, looks, {0, 1}), &ring);
    ParamSet proxy = params;
    proxy.set_frame_height(360);
    EXPECT_NE(&plan.for_object_looks(proxy, looks, {0}), &ring);
}

TEST(Plan, UnknownPassIsAUsageErrorAboutThePassesSetting)
{
    ParamSet params(all_param_defs());
    try {
        Plan p({"flta"}, params);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code(), 2);
        EXPECT_EQ(e.setting().key, "passes");
        EXPECT_NE(std::string(e.what()).find("did you mean 'flat'"),
                  std::string::npos);
        // Flags are the CLI's business, not the library's.
        EXPECT_EQ(std::string(e.what()).find("--"), std::string::npos)
            << e.what();
    }
}

TEST(Plan, StorageIsTheMostPreciseAnyPassAsksFor)
{
    // flat reads the albedo as half; outline's darkened ink reads it too
    // (half); the light passes are read only as luminance.
    GBufferFile file =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/shapes.exr");
    const AovMapping mapping = file.map_aovs({});
    ParamSet params(all_param_defs());
    const Plan plan(Plan::default_passes(), params);
    auto storage_of = [](const std::vector<RoleRequest>& roles, Role role) {
        for (const RoleRequest& r : roles)
            if (r.role == role)
                return int(r.storage);
        return -1;
    };
    const std::vector<RoleRequest> roles =
        plan.roles_to_decode(file.name(), file.channels(), mapping);
    EXPECT_EQ(storage_of(roles, Role::Albedo), int(Storage::Half));
    EXPECT_EQ(storage_of(roles, Role::Normal), int(Storage::Half));
    EXPECT_EQ(storage_of(roles, Role::DiffuseLight), int(Storage::Luminance));
    EXPECT_EQ(storage_of(roles, Role::Position), int(Storage::Float));
    EXPECT_EQ(storage_of(roles, Role::Beauty), -1); // nobody reads it
    // The beauty as flat's base is read at full precision.
    params.set("flat.base", "beauty", "test");
    const std::vector<RoleRequest> beauty =
        Plan({"flat"}, params)
            .roles_to_decode(file.name(), file.channels(), mapping);
    EXPECT_EQ(storage_of(beauty, Role::Beauty), int(Storage::Float));
}

TEST(Plan, MissingRolesNameEveryPassThatNeedsThem)
{
    // Phong light without normals: shade and dots both need them.
    GBufferFile file =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/shapes.exr");
    MappingOptions options;
    AovMapping mapping = file.map_aovs(options);
    mapping.roles[int(Role::Normal)].reset();
    ParamSet params(all_param_defs());
    params.set("light.source", "phong", "test");
    try {
        Plan({"shade", "dots"}, params)
            .roles_to_decode(file.name(), file.channels(), mapping);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("normal (needed by shade, dots)"),
                  std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("shapes.exr"), std::string::npos);
    }
}

TEST(Plan, FallbacksAreReportedOnceToTheWarningSink)
{
    // A G-buffer without UVs or light passes: shade falls back to Phong and
    // to hatching laid on the position pass, and says so, once however
    // often it runs.
    GBuffer gb = render(sphere_scene(), 40, 30);
    gb.plane(Role::Uv) = RolePlane();
    gb.plane(Role::DiffuseLight) = RolePlane();
    gb.source = "sphere.exr";
    const Plan plan({"flat", "shade"}, ParamSet(all_param_defs()));
    const WarningList warnings;
    run_plan(plan, gb, 1, 16, &warnings);
    run_plan(plan, gb, 2, 16, &warnings);
    const std::vector<std::string> lines = warnings.messages();
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_EQ(lines[0].rfind("sphere.exr: no diffuse light pass", 0), 0u)
        << lines[0];
    EXPECT_NE(lines[1].find("shade.space=object: the file has no UV pass; "
                            "laying the pattern on the position pass"),
              std::string::npos)
        << lines[1];
}

TEST(Plan, CompactStorageStaysWithinHalfPrecisionOfFloat)
{
    // The plan decodes light passes as luminance and albedo and normals as
    // half floats. On both Blender renders (default look) that frame is
    // within 2e-3 of the one from full float planes (half's step at 1.0 is
    // 1e-3), and decoding light straight to luminance changes nothing.
    for (const char* scene : {"shapes", "wide"}) {
        GBufferFile file = GBufferFile::open(
            std::string(COMICPASS_TESTDATA "/blender/") + scene + ".exr");
        AovMapping mapping = file.map_aovs({});
        const Plan plan(Plan::default_passes(), ParamSet(all_param_defs()));
        std::vector<RoleRequest> roles =
            plan.roles_to_decode(file.name(), file.channels(), mapping);
        std::vector<RoleRequest> floats = roles, luminance = roles;
        for (RoleRequest& r : floats)
            r.storage = Storage::Float;
        for (RoleRequest& r : luminance)
            r.storage = r.storage == Storage::Half ? Storage::Float : r.storage;
        GBuffer full = file.decoder(mapping, floats).read_all();
        GBuffer lum = file.decoder(mapping, luminance).read_all();
        GBuffer half = file.decoder(mapping, roles).read_all();
        ASSERT_TRUE(half.plane(Role::Albedo).half);
        ASSERT_EQ(lum.plane(Role::DiffuseLight).channels, 1);
        ASSERT_EQ(full.plane(Role::DiffuseLight).channels, 3);
        const Canvas reference = run_plan(plan, full, 2);
        EXPECT_TRUE(bit_identical(reference, run_plan(plan, lum, 2))) << scene;
        const Canvas compact_frame = run_plan(plan, half, 2);
        float worst = 0;
        for (size_t i = 0; i < reference.rgba_pixels().size(); ++i)
            worst = std::max(worst, std::abs(reference.rgba_pixels()[i] -
                                             compact_frame.rgba_pixels()[i]));
        EXPECT_LE(worst, 2e-3f) << scene;
        EXPECT_GT(worst, 0.0f) << scene << ": half storage was not in use";
    }
}

TEST(Plan, EverySubstitutionIsReported)
{
    // Each pass that substitutes something for a missing pass says so,
    // naming what it did instead.
    struct Case {
        std::vector<std::string> passes;
        std::vector<Role> missing;
        std::vector<std::pair<std::string, std::string>> sets;
        const char* says;
    };
    for (const Case& c : {
             Case{{"outline"},
                  {Role::Albedo},
                  {{"outline.ink_mode", "darken"}},
                  "outline.ink_mode=darken needs the albedo pass"},
             Case{{"shade"},
                  {Role::Albedo},
                  {{"shade.ink_mode", "darken"}},
                  "needs the albedo"},
             Case{{"outline"},
                  {Role::Depth},
                  {},
                  "outline.units=relative measures distances against the "
                  "depth pass"},
             Case{{"outline"},
                  {Role::Position},
                  {},
                  "rebuilding positions from depth"},
         }) {
        GBuffer gb = render(sphere_scene(), 40, 30);
        for (Role r : c.missing)
            gb.plane(r) = RolePlane();
        gb.source = "sphere.exr";
        ParamSet params(all_param_defs());
        for (const auto& [k, v] : c.sets)
            params.set(k, v, "test");
        const Plan plan(c.passes, params);
        const WarningList warnings;
        run_plan(plan, gb, 1, 16, &warnings);
        const std::vector<std::string> lines = warnings.messages();
        EXPECT_TRUE(std::any_of(lines.begin(), lines.end(),
                                [&](const std::string& l) {
                                    return l.find(c.says) != std::string::npos;
                                }))
            << c.says << " in: " << OIIO::Strutil::join(lines, " | ");
    }
}

// A message is kept once, with its first source, and counted for others.
TEST(Warnings, EachMessageOnceWithTheCountOfItsSources)
{
    std::vector<std::string> printed;
    const WarningList warnings(
        [&](const std::string& line) { printed.push_back(line); });
    for (const char* frame : {"f1.exr", "f2.exr", "f3.exr"}) {
        warnings.warn(frame, "no normal pass");
        warnings.warn(frame, "no normal pass");
    }
    warnings.warn("f2.exr", "a 16-bit Cryptomatte");
    EXPECT_EQ(printed,
              (std::vector<std::string>{"f1.exr: no normal pass",
                                        "f2.exr: a 16-bit Cryptomatte"}));
    EXPECT_EQ(warnings.messages(), printed);
    const std::vector<WarningList::Repeated> repeated = warnings.repeated();
    ASSERT_EQ(repeated.size(), 1u);
    EXPECT_EQ(repeated[0].message, "no normal pass");
    EXPECT_EQ(repeated[0].sources, 3u);
}
