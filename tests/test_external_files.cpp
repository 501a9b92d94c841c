// comicpass tests: files nobody on the team made (testdata/external: the
// OpenEXR sample images, Cryptomatte samples, Arnold, Karma and Gaffer
// files), run end to end as a user runs them.
#include <cmath>
#include <filesystem>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <comicpass/batch.h>
#include <comicpass/plan.h>

#include "synthetic.h"

using namespace comicpass;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

std::string external(const std::string& name)
{
    return COMICPASS_TESTDATA "/external/" + name;
}

/// Render `input` with `passes` and `sets` to a scratch file `output`,
/// as the CLI does.
void render(const std::string& input, const std::string& output,
            const std::vector<std::string>& passes, const Settings& sets,
            OutputOptions options)
{
    ParamSet params(all_param_defs());
    for (const auto& [key, value] : sets)
        params.set(key, value, "test");
    const Plan plan(passes, params);
    const WarningList warnings;
    RenderSettings settings;
    settings.plan = &plan;
    settings.warnings = &warnings;
    settings.threads = 2;
    options.path = output;
    settings.output = options;
    render_frame(settings, default_color_management(), {1, input, output});
}

/// Samples of `path` that are NaN or infinite, over every channel.
size_t non_finite_samples(const std::string& path)
{
    OIIO::ImageBuf out(path);
    EXPECT_TRUE(out.read(0, 0, true, OIIO::TypeFloat)) << out.geterror();
    const OIIO::ImageBufAlgo::PixelStats stats =
        OIIO::ImageBufAlgo::computePixelStats(out);
    size_t bad = 0;
    for (size_t c = 0; c < stats.nancount.size(); ++c)
        bad += stats.nancount[c] + stats.infcount[c];
    return bad;
}

} // namespace

TEST(ExternalFiles, NonFiniteInputGivesFiniteOutput)
{
    // NaN and Inf in the beauty and alpha, and every half value: no output
    // channel may carry them on, the kept input layers included.
    for (const char* name :
         {"TestImages_BrightRingsNanInf.exr", "TestImages_AllHalfValues.exr"})
        for (OIIO::TypeDesc type : {OIIO::TypeHalf, OIIO::TypeFloat}) {
            // A name per case: OIIO's image cache would serve a rewritten
            // file's old pixels.
            const std::string out = testkit::temp_path(
                std::string("finite_") + type.c_str() + "_" + name);
            OutputOptions options;
            options.data_type = type;
            options.keep_layers = true;
            options.masks = true;
            render(external(name), out, {"flat"}, {{"flat.base", "beauty"}},
                   options);
            EXPECT_EQ(non_finite_samples(out), 0u) << name << " " << type;
            // The input does have them: the test is not vacuous.
            EXPECT_GT(non_finite_samples(external(name)), 0u);
        }
}
