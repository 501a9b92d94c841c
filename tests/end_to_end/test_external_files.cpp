// comicpass tests: files nobody on the team made (testdata/external: the
// OpenEXR sample images, Cryptomatte samples, Arnold, Karma and Gaffer
// files), run end to end as a user runs them.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <comicpass/plan.h>
#include <comicpass/render.h>

#include "synthetic.h"

using namespace comicpass;

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

std::string external(const std::string& name)
{
    return COMICPASS_TESTDATA "/external/" + name;
}

/// What a test renders beyond the file: the CLI's choices.
struct RunChoices {
    OutputOptions options;
    const ColorManagement* color = &default_color_management();
    std::vector<std::string> views;        ///< --views
    const WarningList* warnings = nullptr; ///< where warnings go, if kept
};

/// Render `input` with `passes` and `sets` to a scratch file `output`,
/// as the CLI does.
void render(const std::string& input, const std::string& output,
            const std::vector<std::string>& passes, const Settings& sets,
            const RunChoices& run)
{
    ParamSet params(all_param_defs());
    for (const auto& [key, value] : sets)
        params.set(key, value, "test");
    const Plan plan(passes, params);
    const WarningList ignored;
    RenderSettings settings;
    settings.plan = &plan;
    settings.warnings = run.warnings ? run.warnings : &ignored;
    settings.threads = 2;
    settings.views = run.views;
    OutputOptions options = run.options;
    options.path = output;
    settings.output = options;
    render_frame(settings, *run.color, {1, input, output});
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
        for (SampleType type : {SampleType::Half, SampleType::Float}) {
            // A name per case: OIIO's image cache would serve a rewritten
            // file's old pixels.
            const std::string out = testkit::temp_path(
                std::string("finite_") + sample_type_name(type) + "_" + name);
            OutputOptions options;
            options.data_type = type;
            options.keep_layers = true;
            options.masks = true;
            render(external(name), out, {"flat"}, {{"flat.base", "beauty"}},
                   {options});
            EXPECT_EQ(non_finite_samples(out), 0u)
                << name << " " << sample_type_name(type);
            // The input does have them: the test is not vacuous.
            EXPECT_GT(non_finite_samples(external(name)), 0u);
        }
}

TEST(ExternalFiles, ChromaticitiesAreTheInputColourSpace)
{
    // Carrots declares ACES AP0 primaries and nothing else: it reads as
    // ACES2065-1, exactly as if that space were given, and not as the
    // scene_linear default (Rec.709).
    const std::string input = external("ScanLines_Carrots.exr");
    auto beauty = [&](const std::string& name,
                      const std::vector<std::pair<Role, std::string>>& spaces) {
        ColorOptions options;
        options.input_spaces = spaces;
        const ColorManagement color(options);
        const std::string out = testkit::temp_path("carrots_" + name + ".exr");
        OutputOptions output;
        output.data_type = SampleType::Float;
        render(input, out, {"flat"}, {{"flat.base", "beauty"}},
               {output, &color});
        OIIO::ImageBuf buf(out);
        EXPECT_TRUE(buf.read(0, 0, true, OIIO::TypeFloat));
        return buf;
    };
    const OIIO::ImageBuf declared = beauty("declared", {}),
                         aces = beauty("aces", {{Role::Beauty, "ACES2065-1"}}),
                         rec709 =
                             beauty("rec709",
                                    {{Role::Beauty, "Linear Rec.709 (sRGB)"}});
    EXPECT_EQ(OIIO::ImageBufAlgo::compare(declared, aces, 0, 0).nfail, 0u);
    EXPECT_GT(OIIO::ImageBufAlgo::compare(declared, rec709, 1e-3f, 1e-3f).nfail,
              1000u);
    // The output says what it holds: the working space's primaries.
    const OIIO::ParamValue* xy = declared.spec().find_attribute(
        "chromaticities", OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 8));
    ASSERT_NE(xy, nullptr);
    EXPECT_FLOAT_EQ(xy->get_float_indexed(0), 0.64f);   // Rec.709 red x
    EXPECT_FLOAT_EQ(xy->get_float_indexed(7), 0.3290f); // D65 white y
}

TEST(ExternalFiles, OutputKeepsTheInputsDescriptiveMetadata)
{
    // A frame with the header a production renderer and pipeline give it.
    const std::string input = testkit::temp_path("metadata_in.exr");
    {
        OIIO::ImageSpec spec(8, 6, 4, OIIO::TypeHalf);
        spec.attribute("PixelAspectRatio", 2.0f);
        const int fps[2] = {24000, 1001};
        spec.attribute("framesPerSecond", OIIO::TypeRational, fps);
        const unsigned int timecode[2] = {0x01020304u, 0u};
        spec.attribute("smpte:TimeCode", OIIO::TypeTimeCode, timecode);
        spec.attribute("Copyright", "Studio X");
        spec.attribute("ImageDescription", "take 3");
        spec.attribute("DateTime", "2026:12:01 10:00:00");
        const float w2c[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1};
        spec.attribute("worldToCamera", OIIO::TypeMatrix44, w2c);
        spec.attribute("worldToNDC", OIIO::TypeMatrix44, w2c);
        spec.attribute("arnold/camera/fov", 54.0f);   // a renderer's camera
        spec.attribute("studio/shot", "sq010_sh020"); // not carried
        std::vector<float> pixels(8 * 6 * 4, 0.5f);
        auto out = OIIO::ImageOutput::create(input);
        ASSERT_TRUE(out && out->open(input, spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, pixels.data()));
        out->close();
    }
    const std::string output = testkit::temp_path("metadata_out.exr");
    render(input, output, {"flat"}, {{"flat.base", "beauty"}}, {});
    OIIO::ImageBuf buf(output);
    ASSERT_TRUE(buf.read());
    const OIIO::ImageSpec& spec = buf.spec();
    EXPECT_FLOAT_EQ(spec.get_float_attribute("PixelAspectRatio"), 2.0f);
    const OIIO::ParamValue* fps =
        spec.find_attribute("framesPerSecond", OIIO::TypeRational);
    ASSERT_NE(fps, nullptr);
    EXPECT_EQ(static_cast<const int*>(fps->data())[0], 24000);
    EXPECT_EQ(static_cast<const int*>(fps->data())[1], 1001);
    const OIIO::ParamValue* tc =
        spec.find_attribute("smpte:TimeCode", OIIO::TypeTimeCode);
    ASSERT_NE(tc, nullptr);
    EXPECT_EQ(static_cast<const unsigned int*>(tc->data())[0], 0x01020304u);
    EXPECT_EQ(spec.get_string_attribute("Copyright"), "Studio X");
    EXPECT_EQ(spec.get_string_attribute("ImageDescription"), "take 3");
    EXPECT_EQ(spec.get_string_attribute("DateTime"), "2026:12:01 10:00:00");
    for (const char* matrix : {"worldToCamera", "worldToNDC"}) {
        const OIIO::ParamValue* m =
            spec.find_attribute(matrix, OIIO::TypeMatrix44);
        ASSERT_NE(m, nullptr) << matrix;
        const float* values = static_cast<const float*>(m->data());
        EXPECT_FLOAT_EQ(values[12], 1.0f) << matrix;
        EXPECT_FLOAT_EQ(values[14], 3.0f) << matrix;
    }
    EXPECT_FLOAT_EQ(spec.get_float_attribute("arnold/camera/fov"), 54.0f);
    EXPECT_EQ(spec.find_attribute("studio/shot"), nullptr)
        << "only --keep-layers keeps the rest of the header";
}

TEST(ExternalFiles, KeepLayersKeepsEveryPart)
{
    // OpenEXR's multi-part beach ball: ten parts over three data windows,
    // two views. With --keep-layers every part survives: those over the
    // frame's pixels as its layers, the others as parts of their own, with
    // their names, views, windows and pixels; the frame's part says the
    // view it was made from.
    const std::string input = external("Beachball_multipart.0001.exr");
    const std::string output = testkit::temp_path("kept_parts.exr");
    RunChoices run;
    run.options.keep_layers = true;
    run.views = {"left"};
    render(input, output, {"flat"}, {{"flat.base", "beauty"}}, run);

    const GBufferFile reader = GBufferFile::open(input);
    auto out = OIIO::ImageInput::open(output);
    auto in = OIIO::ImageInput::open(input);
    ASSERT_TRUE(out && in);
    std::map<std::string, int> out_parts;
    for (int s = 0; out->seek_subimage(s, 0); ++s)
        out_parts[out->spec().get_string_attribute("oiio:subimagename")] = s;
    ASSERT_TRUE(out->seek_subimage(0, 0));
    EXPECT_EQ(out->spec().get_string_attribute("view"), "left");
    const OIIO::ImageSpec frame = out->spec();
    int separate = 0;
    for (int s = 0; in->seek_subimage(s, 0); ++s) {
        const OIIO::ImageSpec part = in->spec();
        const std::string name = part.get_string_attribute("oiio:subimagename");
        auto pixels = [](const OIIO::ImageSpec& spec) {
            OIIO::ROI roi = OIIO::get_roi(spec);
            roi.chbegin = roi.chend = 0;
            return roi;
        };
        if (pixels(part) == pixels(frame)) {
            // Named as the reader names them (a view's channels in the
            // single-part multi-view convention: left.R, forward.left.u).
            for (const ChannelInfo& c : reader.channels())
                if (c.subimage == s)
                    EXPECT_GE(frame.channelindex(c.name), 0) << c.name;
            continue;
        }
        ++separate;
        ASSERT_EQ(out_parts.count(name), 1u) << name << " was dropped";
        OIIO::ImageBuf a(input), b(output);
        ASSERT_TRUE(a.read(s, 0, true) && b.read(out_parts[name], 0, true));
        EXPECT_EQ(b.spec().channelnames, part.channelnames) << name;
        EXPECT_EQ(pixels(b.spec()), pixels(part)) << name;
        EXPECT_EQ(b.spec().get_string_attribute("view"),
                  part.get_string_attribute("view"))
            << name;
        EXPECT_EQ(OIIO::ImageBufAlgo::compare(a, b, 0, 0).nfail, 0u) << name;
    }
    EXPECT_EQ(separate, 7);
}

namespace {

/// Render `input` to `output` at the defaults, as the CLI does with
/// `--views views`.
void render_views(const std::string& input, const std::string& output,
                  const std::vector<std::string>& views)
{
    RunChoices run;
    run.views = views;
    render(input, output, Plan::default_passes(), {}, run);
}

OIIO::ImageBuf read_part(const std::string& path, int part)
{
    OIIO::ImageBuf buf(path);
    EXPECT_TRUE(buf.read(part, 0, true, OIIO::TypeFloat)) << buf.geterror();
    return buf;
}

} // namespace

TEST(ExternalFiles, StereoRendersEveryViewIntoItsOwnPart)
{
    // A Blender stereo render (multi-view multilayer EXR): both views by
    // default, as a multi-part EXR with a part per view, each the frame that
    // view alone gives; with %V, one file per view, the same pixels.
    const std::string input = COMICPASS_TESTDATA "/blender/shapes_stereo.exr";
    const std::string both = testkit::temp_path("stereo_both.exr");
    render_views(input, both, {});
    auto in = OIIO::ImageInput::open(both);
    ASSERT_TRUE(in);
    std::vector<std::string> views;
    for (int s = 0; in->seek_subimage(s, 0); ++s)
        views.push_back(in->spec().get_string_attribute("view"));
    EXPECT_EQ(views, (std::vector<std::string>{"left", "right"}));
    const std::string per_view = testkit::temp_path("stereo_%V.exr");
    render_views(input, per_view, {});
    for (int v = 0; v < 2; ++v) {
        const std::string alone =
            testkit::temp_path("stereo_" + views[size_t(v)] + "_alone.exr");
        render_views(input, alone, {views[size_t(v)]});
        const OIIO::ImageBuf part = read_part(both, v),
                             single = read_part(alone, 0),
                             named = read_part(
                                 view_output_path(per_view, views[size_t(v)]),
                                 0);
        EXPECT_EQ(OIIO::ImageBufAlgo::compare(part, single, 0, 0).nfail, 0u)
            << views[size_t(v)];
        EXPECT_EQ(OIIO::ImageBufAlgo::compare(named, single, 0, 0).nfail, 0u)
            << views[size_t(v)];
        EXPECT_EQ(single.spec().get_string_attribute("view"), views[size_t(v)]);
    }
    // The two eyes see different pictures.
    EXPECT_GT(OIIO::ImageBufAlgo::compare(read_part(both, 0),
                                          read_part(both, 1), 0.01f, 0.01f)
                  .nfail,
              100u);
}

TEST(ExternalFiles, LayersOfDifferentViewsNeverMerge)
{
    // Single part (views in channel names, the default view's without) and
    // one part per view (a view attribute per part).
    for (const char* name : {"Beachball_singlepart.0001.exr",
                             "gaffer_channelTestMultiViewPartPerView.exr",
                             "gaffer_channelTestMultiViewSinglePart.exr"}) {
        GBufferFile file = GBufferFile::open(external(name));
        ASSERT_EQ(file.views().size(), 2u) << name;
        std::vector<int> seen;
        for (const std::string& view : file.views()) {
            MappingOptions options;
            options.view = view;
            const AovMapping m = file.map_aovs(options);
            ASSERT_TRUE(m.has(Role::Beauty)) << name << " " << view;
            for (int c : m[Role::Beauty]->channels) {
                EXPECT_EQ(file.channels()[size_t(c)].view, view) << name;
                seen.push_back(c);
            }
        }
        std::sort(seen.begin(), seen.end());
        EXPECT_EQ(std::unique(seen.begin(), seen.end()), seen.end())
            << name << ": two views share a beauty channel";
        // Within a view, one layer has each component once.
        for (const std::string& view : file.views()) {
            std::set<std::string> names;
            for (const ChannelInfo& c : file.channels())
                if (c.view == view)
                    EXPECT_TRUE(
                        names.insert(c.layer + "." + c.component).second)
                        << name << ": " << c.name;
        }
    }
}

TEST(ExternalFiles, UnknownPrimariesAreReported)
{
    // Chromaticities of no space the config knows: read as scene_linear,
    // and said so.
    const std::string input = testkit::temp_path("odd_primaries.exr");
    {
        OIIO::ImageSpec spec(4, 4, 3, OIIO::TypeHalf);
        const float xy[8] = {0.68f, 0.32f, 0.265f,  0.69f,
                             0.15f, 0.06f, 0.3127f, 0.329f}; // P3-D65
        spec.attribute("chromaticities",
                       OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 8), xy);
        std::vector<float> pixels(4 * 4 * 3, 0.25f);
        auto out = OIIO::ImageOutput::create(input);
        ASSERT_TRUE(out && out->open(input, spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, pixels.data()));
        out->close();
    }
    const WarningList warnings;
    RunChoices run;
    run.warnings = &warnings;
    render(input, testkit::temp_path("odd_primaries_out.exr"), {"flat"},
           {{"flat.base", "beauty"}}, run);
    const std::vector<std::string> lines = warnings.messages();
    ASSERT_EQ(lines.size(), 1u);
    EXPECT_NE(lines[0].find("match no known colour space"), std::string::npos)
        << lines[0];
}
