// comicpass tests: per-object looks as declared: selectors, look files'
// [[objects]] tables, and the check of each look before any file is read.
#include <gtest/gtest.h>

#include <comicpass/error.h>
#include <comicpass/object_looks.h>
#include <comicpass/plan.h>

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(ObjectLooks, SelectorsAndLookFileTables)
{
    const ObjectSelector s = parse_object_selector("material:/shop/*", "t");
    EXPECT_EQ(s.kind, MatteKind::Material);
    EXPECT_EQ(s.pattern, "/shop/*");
    EXPECT_NE(error_of([] {
                  parse_object_selector("ring", "--set-for");
              }).find("expected object:NAME, material:NAME or asset:NAME"),
              std::string::npos);
    EXPECT_NE(error_of([] {
                  parse_object_selector("object:", "--set-for");
              }).find("is not an object selector"),
              std::string::npos);

    ParamSet params(all_param_defs());
    std::vector<std::string> passes;
    std::vector<ObjectLook> looks;
    apply_look_text(R"(outline.radius = 2
[[objects]]
match = ["ring", "pole.*"]
passes = ["flat", "outline"]
outline.ink_color = [1.0, 0.0, 0.0]
[[materials]]
match = "blue"
[materials.shade]
density = 20.0
)",
                    "look.toml", params, &passes, &looks);
    ASSERT_EQ(looks.size(), 2u);
    EXPECT_EQ(looks[0].selectors_text(), "object:ring, object:pole.*");
    EXPECT_EQ(looks[0].source, "look.toml:2");
    ASSERT_TRUE(looks[0].passes.has_value());
    EXPECT_EQ(looks[0].passes->size(), 2u);
    ASSERT_EQ(looks[0].assignments.size(), 1u);
    EXPECT_EQ(looks[0].assignments[0].key, "outline.ink_color");
    EXPECT_EQ(looks[1].selectors_text(), "material:blue");
    ASSERT_EQ(looks[1].assignments.size(), 1u);
    EXPECT_EQ(looks[1].assignments[0].key, "shade.density");
    // The run's own parameters are not the objects' ones.
    EXPECT_EQ(params.source("outline.radius"), "look.toml:1");
    EXPECT_EQ(params.source("outline.ink_color"), "default");

    const std::string no_match = error_of([&] {
        apply_look_text("[[objects]]\nshade.density = 3.0\n", "l.toml", params,
                        &passes, &looks);
    });
    EXPECT_NE(no_match.find("l.toml:1: a [[objects]] entry needs match"),
              std::string::npos)
        << no_match;
    // A bad key is found when the looks are checked, before any file.
    std::vector<ObjectLook> typo;
    apply_look_text("[[objects]]\nmatch = \"ring\"\noutline.ink_colr = 1.0\n",
                    "t.toml", params, &passes, &typo);
    const std::string bad_key = error_of(
        [&] { check_object_looks(typo, params, Plan::default_passes()); });
    EXPECT_NE(bad_key.find("t.toml:3"), std::string::npos) << bad_key;
    EXPECT_NE(bad_key.find("did you mean 'outline.ink_color'"),
              std::string::npos)
        << bad_key;
}
