// comicpass tests: the parameter table, --set parsing and look files.
#include <fstream>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <comicpass/error.h>
#include <comicpass/params.h>

#include "params/toml_text.h"
#include "passes/pass.h"

using namespace comicpass;

namespace {

struct Demo {
    float width;
    int radius;
    bool on;
    glm::vec3 color;
    enum class Kernel { Square, Circle } kernel;
};

const ParamTable<Demo>& demo_table()
{
    static const ParamTable<Demo> t =
        ParamTable<Demo>("demo")
            .real(&Demo::width, "width", 1.5f, 0.0f, 10.0f, "line width")
            .integer(&Demo::radius, "radius", 2, 0, 16, "kernel radius")
            .flag(&Demo::on, "on", true, "switch")
            .color(&Demo::color, "color", {0, 0, 0}, "ink colour")
            .choice(&Demo::kernel, "kernel", Demo::Kernel::Circle,
                    {"square", "circle"}, "kernel shape");
    return t;
}

std::string usage_error(const std::function<void()>& f)
{
    try {
        f();
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::Usage);
        EXPECT_EQ(e.exit_code(), 2);
        return e.what();
    }
    ADD_FAILURE() << "no error thrown";
    return "";
}

} // namespace

TEST(Params, DefaultsComeFromTheTable)
{
    ParamSet set(demo_table().defs());
    Demo d = demo_table().resolve(set);
    EXPECT_FLOAT_EQ(d.width, 1.5f);
    EXPECT_EQ(d.radius, 2);
    EXPECT_TRUE(d.on);
    EXPECT_EQ(d.kernel, Demo::Kernel::Circle);
    EXPECT_EQ(set.source("demo.radius"), "default");
}

TEST(Params, SetParsesEveryType)
{
    ParamSet set(demo_table().defs());
    set.set("demo.width", "2.25", "--set");
    set.set("demo.radius", "7", "--set");
    set.set("demo.on", "off", "--set");
    set.set("demo.color", "#ff8000", "--set");
    set.set("demo.kernel", "square", "--set");
    Demo d = demo_table().resolve(set);
    EXPECT_FLOAT_EQ(d.width, 2.25f);
    EXPECT_EQ(d.radius, 7);
    EXPECT_FALSE(d.on);
    EXPECT_NEAR(d.color.g, 128.0f / 255.0f, 1e-6f);
    EXPECT_EQ(d.kernel, Demo::Kernel::Square);
    set.set("demo.color", "0.1, 0.2,0.3", "--set");
    EXPECT_FLOAT_EQ(demo_table().resolve(set).color.b, 0.3f);
}

TEST(Params, OutOfRangeNamesKeySourceAndRange)
{
    ParamSet set(demo_table().defs());
    std::string msg = usage_error(
        [&] { set.set("demo.radius", "40", "--set demo.radius=40"); });
    EXPECT_NE(msg.find("--set demo.radius=40"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0 .. 16"), std::string::npos) << msg;
    EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
    msg = usage_error([&] { set.set("demo.width", "wide", "--set"); });
    EXPECT_NE(msg.find("not a number"), std::string::npos) << msg;
    msg = usage_error([&] { set.set("demo.color", "1,2", "--set"); });
    EXPECT_NE(msg.find("demo.color"), std::string::npos) << msg;
    // The value is unchanged after a rejected set.
    EXPECT_EQ(demo_table().resolve(set).radius, 2);
}

TEST(Params, UnknownKeySuggestsClosest)
{
    ParamSet set(demo_table().defs());
    std::string msg =
        usage_error([&] { set.set("demo.widht", "1", "look.toml:12"); });
    EXPECT_NE(msg.find("look.toml:12: 'demo.widht' is not a parameter (did you "
                       "mean 'demo.width'?)"),
              std::string::npos)
        << msg;
    msg = usage_error([&] { set.set("zzzzzz.qqqqqq", "1", "--set"); });
    EXPECT_EQ(msg.find("did you mean"), std::string::npos) << msg;
}

TEST(Params, FormatRoundTrips)
{
    for (const ParamDef& d : demo_table().defs()) {
        ParamValue v = d.parse(d.format(d.default_value), "test");
        EXPECT_EQ(d.format(v), d.format(d.default_value)) << d.key;
    }
    for (const ParamDef& d : all_param_defs()) {
        ParamValue v = d.parse(d.format(d.default_value), "test");
        EXPECT_EQ(d.format(v), d.format(d.default_value)) << d.key;
        EXPECT_FALSE(d.doc.empty()) << d.key;
    }
}

TEST(Params, EveryRegisteredKeyIsPassDotName)
{
    for (const PassInfo& pass : pass_registry())
        for (const ParamDef& d : *pass.params)
            EXPECT_EQ(d.key.rfind(pass.name + ".", 0), 0u) << d.key;
}

TEST(Looks, FileKeysWithLineNumbers)
{
    std::string path = ::testing::TempDir() + "/look.toml";
    std::ofstream(path) << "# comment\n[flat]\nbase = \"beauty\"\n";
    ParamSet set(all_param_defs());
    apply_look(path, set, nullptr);
    EXPECT_EQ(set.def("flat.base").format(set.get("flat.base")), "beauty");
    EXPECT_EQ(set.source("flat.base"), path + ":3");

    std::ofstream(path)
        << "passes = [\"flat\"]\n\n[flat]\nbase = \"albedo\"\nnope = 1\n";
    ParamSet set2(all_param_defs());
    std::vector<std::string> passes;
    std::string msg = usage_error([&] { apply_look(path, set2, &passes); });
    EXPECT_NE(msg.find(path + ":5: 'flat.nope' is not a parameter"),
              std::string::npos)
        << msg;
}

TEST(Looks, SyntaxErrorsHaveLineAndColumn)
{
    std::string path = ::testing::TempDir() + "/broken.toml";
    std::ofstream(path) << "[flat]\nbase = = 3\n";
    ParamSet set(all_param_defs());
    std::string msg = usage_error([&] { apply_look(path, set, nullptr); });
    EXPECT_NE(msg.find(path + ":2:"), std::string::npos) << msg;
}

// A look file nested deeper than 64 is refused from its text, with the
// line, before toml++ builds (and recursively frees) a table per segment;
// 30,000 segments in 60 KB used to crash the tool. At 64 the nesting
// passes and the key is checked as any other.
TEST(Looks, DeepNestingIsRefusedWithItsLine)
{
    const auto dotted = [](int segments) {
        std::string key = "outline";
        for (int i = 1; i < segments; ++i)
            key += ".a";
        return key;
    };
    ParamSet set(all_param_defs());
    for (const std::string& text :
         {"# deep\n" + dotted(30000) + " = 1\n",
          "[outline]\n[" + dotted(30000) + "]\n",
          "[outline]\nx = " + std::string(30000, '[') + "\n",
          "[[objects]]\n" + dotted(20000) + " = 1\n"}) {
        const std::string msg = usage_error(
            [&] { apply_look_text(text, "deep.toml", set, nullptr); });
        EXPECT_NE(msg.find("deep.toml:2: tables nested "), std::string::npos)
            << msg.substr(0, 200);
        EXPECT_NE(msg.find("a look file may nest them at most 64 deep"),
                  std::string::npos)
            << msg.substr(0, 200);
    }
    const std::string at_limit = usage_error([&] {
        apply_look_text(dotted(64) + " = 1\n", "at.toml", set, nullptr);
    });
    EXPECT_NE(at_limit.find("is not a parameter"), std::string::npos)
        << at_limit.substr(0, 200);
    const std::string past = usage_error([&] {
        apply_look_text(dotted(65) + " = 1\n", "past.toml", set, nullptr);
    });
    EXPECT_NE(past.find("past.toml:1: tables nested 65 deep"),
              std::string::npos)
        << past.substr(0, 200);
}

// The depth read from the text is the depth of the tree toml++ parses,
// for each way TOML nests, strings and comments not counted.
TEST(Looks, NestingReadFromTheTextIsTheTreesDepth)
{
    const std::pair<const char*, int> cases[] = {
        {"a = 1", 1},
        {"a.b.c = 1", 3},
        {"[x]\na.b = 1", 3},
        {"[x.y]\n[[x.z]]\nw = 2", 4},
        {"a = [[1], [2, [3]]]", 4},
        {"a = [{b.c = {d = 1}}]", 5},
        {"\"a.b.c\" = 1 # x.y.z = [[[", 1},
        {"a = \"\"\"\n[q.r.s.t]\n\"\"\"\nb.c = 'x.y'", 2},
        {"a = [\n  1,\n  [2],\n]\nb = {}", 3},
    };
    for (const auto& [text, depth] : cases) {
        EXPECT_EQ(toml_nesting(text).depth, depth) << text;
    }
    EXPECT_EQ(toml_nesting("a = 1\n\nb.c.d = 1\n").line, 3);
}

// toml++ 3.3 reaches __builtin_unreachable on characters such as U+039E
// where it asks whether they are whitespace (found by the look fuzzer), so
// it is given the same document in ASCII: strings keep their values
// (escaped), comments lose their characters, and anywhere else such a
// character is refused with its line.
TEST(Looks, TomlIsParsedInAsciiWithTheSameValues)
{
    const std::pair<std::string, std::string> rewritten[] = {
        {"a = \"Caf\xc3\xa9\"", R"(a = "Caf\u00E9")"},
        {"a = 'C:\\x \"q\" \xce\x9e'", R"(a = "C:\\x \"q\" \u039E")"},
        {"\"\xf0\x9f\x99\x82\" = 1 # d\xc3\xa9j\xc3\xa0",
         R"("\U0001F642" = 1 # d?j?)"},
        {R"(a = '''x''y''''')", R"(a = """x''y''""")"},
        {"a = \"\"\"\"q\\\"\xc3\xa9\"\"\"\"", R"(a = """\"q\"\u00E9\"""")"},
        {"a = ''\nb = \"\"", "a = \"\"\nb = \"\""},
    };
    for (const auto& [text, ascii] : rewritten) {
        EXPECT_EQ(toml_ascii(text, "t.toml"), ascii) << text;
        // The same document to toml++.
        EXPECT_EQ(toml::parse(text), toml::parse(toml_ascii(text, "t.toml")))
            << text;
    }
    const auto refused = [](const char* text) {
        return usage_error([&] { toml_ascii(text, "k.toml"); });
    };
    EXPECT_EQ(refused("[outline]\nradius\xce\x9e = 3\n"),
              "k.toml:2: a character that is not ASCII outside a string or "
              "comment; expected keys of ASCII letters, digits, '-' and '_' "
              "(quote any other key: \"name\" = 1)");
    EXPECT_EQ(refused("a = \"\xc3(\""),
              "k.toml:1: bytes that are not UTF-8; expected a look file in "
              "UTF-8");
    ParamSet set(all_param_defs());
    EXPECT_NO_THROW(apply_look_text(
        "# d\xc3\xa9j\xc3\xa0 vu\n[flat]\nbase = 'albedo' # \xc3\xa9\n",
        "ok.toml", set, nullptr));
}

TEST(Looks, BuiltinsApplyCleanly)
{
    for (const std::string& name : builtin_look_names()) {
        ParamSet set(all_param_defs());
        std::vector<std::string> passes;
        EXPECT_NO_THROW(apply_look(name, set, &passes)) << name;
    }
}

TEST(Params, RenamedParametersKeepTheirFormerKeys)
{
    // The scene's light moved from shade.* to its own group, light.*: look
    // files and scripts that use the former keys keep working.
    ParamSet params(all_param_defs());
    params.set("shade.exposure", "2", "test");
    params.set("shade.light", "phong", "test");
    EXPECT_EQ(std::get<float>(params.get("light.exposure")), 2.0f);
    EXPECT_EQ(std::get<int>(params.get("light.source")), 2);
    EXPECT_EQ(params.def("shade.threshold").key, "light.threshold");
    // Listed under the new key only, naming the former one.
    size_t listed = 0;
    for (const ParamDef& d : all_param_defs())
        listed += d.key == "light.threshold" || d.key == "shade.threshold";
    EXPECT_EQ(listed, 1u);
    EXPECT_NE(params.def("light.threshold")
                  .doc_text()
                  .find("formerly shade.threshold"),
              std::string::npos);
}

namespace {
struct SizedParams {
    float width, opacity;
};
const ParamTable<SizedParams>& sized_table()
{
    static const ParamTable<SizedParams> table =
        ParamTable<SizedParams>("test")
            .real(&SizedParams::width, "width", 2.0f, 0.0f, 32.0f, "px")
            .pixel_size()
            .real(&SizedParams::opacity, "opacity", 0.5f, 0.0f, 1.0f, "-");
    return table;
}
} // namespace

TEST(Params, PixelSizesScaleWithTheFrameHeight)
{
    std::vector<ParamDef> defs = size_table().defs();
    defs.insert(defs.end(), sized_table().defs().begin(),
                sized_table().defs().end());
    ParamSet params(defs);
    // No frame yet (--list-params, validation): as given.
    EXPECT_EQ(params.pixel_scale(), 1.0f);
    EXPECT_EQ(sized_table().resolve(params).width, 2.0f);
    // A 540-line proxy of the 1080-line reference: half the pixels; what
    // is not a pixel size stays.
    params.set_frame_height(540);
    EXPECT_EQ(params.pixel_scale(), 0.5f);
    EXPECT_EQ(sized_table().resolve(params).width, 1.0f);
    EXPECT_EQ(sized_table().resolve(params).opacity, 0.5f);
    params.set_frame_height(2160);
    EXPECT_EQ(sized_table().resolve(params).width, 4.0f);
    // Another reference; or pixels at any height.
    params.set("size.reference_height", "720", "test");
    EXPECT_EQ(sized_table().resolve(params).width, 6.0f);
    params.set("size.mode", "pixels", "test");
    EXPECT_EQ(params.pixel_scale(), 1.0f);
    EXPECT_EQ(sized_table().resolve(params).width, 2.0f);
    // Listed with their unit.
    EXPECT_EQ(params.def("test.width").range_text(), "0 .. 32 px");
    EXPECT_EQ(params.def("test.opacity").range_text(), "0 .. 1");
}

namespace {
struct HeldParams {
    float width;
};
const ParamTable<HeldParams>& held_table()
{
    static const ParamTable<HeldParams> table =
        ParamTable<HeldParams>("held")
            .real(&HeldParams::width, "width", 2.0f, 0.0f, 32.0f, "px")
            .pixel_size(1.0f);
    return table;
}
} // namespace

TEST(Params, APixelSizeIsHeldAtItsSmallestDrawableSize)
{
    std::vector<ParamDef> defs = size_table().defs();
    defs.insert(defs.end(), held_table().defs().begin(),
                held_table().defs().end());
    ParamSet params(defs);
    // 540 lines: 2 px scales to 1 px, which can be drawn.
    params.set_frame_height(540);
    EXPECT_EQ(held_table().resolve(params).width, 1.0f);
    EXPECT_FALSE(params.drawn_sizes()[0].held);
    // 180 lines: 0.33 px is held at a pixel.
    params.set_frame_height(180);
    EXPECT_EQ(held_table().resolve(params).width, 1.0f);
    ASSERT_EQ(params.drawn_sizes().size(), 1u);
    EXPECT_TRUE(params.drawn_sizes()[0].held);
    EXPECT_EQ(params.drawn_sizes()[0].drawn, 1.0f);
    EXPECT_EQ(params.drawn_scale_text({"held"}),
              "pixel sizes drawn at 0.167 of their 1080-line size (180-line "
              "frame); held at their smallest drawable sizes: held.width 1 px "
              "(0.33 scaled)");
    // Only the sizes of the passes run are named.
    EXPECT_EQ(params.drawn_scale_text({"other"}),
              "pixel sizes drawn at 0.167 of their 1080-line size (180-line "
              "frame)");
    // A value given below the smallest drawable size is never enlarged
    // past it: held at what was given.
    params.set("held.width", "0.5", "test");
    EXPECT_EQ(held_table().resolve(params).width, 0.5f);
    // Larger frames scale as before, up and down to the reference.
    params.set("held.width", "2", "test");
    params.set_frame_height(2160);
    EXPECT_EQ(held_table().resolve(params).width, 4.0f);
    params.set_frame_height(1080);
    EXPECT_EQ(params.drawn_scale_text({"held"}),
              "pixel sizes as given (1080-line frame, the reference)");
    EXPECT_NE(params.def("held.width").doc_text().find("1 px at least"),
              std::string::npos);
}

TEST(Params, EveryPixelSizeIsDeclaredAsOne)
{
    // The sizes the README names as scaling with the frame, and no others.
    std::vector<std::string> pixel_sizes;
    for (const ParamDef& d : all_param_defs())
        if (d.pixel_size)
            pixel_sizes.push_back(d.key);
    EXPECT_EQ(pixel_sizes,
              (std::vector<std::string>{
                  "page.texel_size", "stroke.taper", "stroke.min_length",
                  "shade.pitch", "dots.pitch", "dots.reach", "halftone.pitch",
                  "outline.radius", "outline.min_radius", "outline.distortion",
                  "outline.distortion_scale"}));
}
