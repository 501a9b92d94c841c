// comicpass tests: SVG and PDF frames, drawn by the clients artists use:
// librsvg (rsvg-convert), poppler (pdftoppm) and, where it is installed,
// Inkscape; the SVG checked as XML by libxml2 (xmllint).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <comicpass/plan.h>

#include "freestyle_lines.h"
#include "synthetic.h"

using namespace comicpass;

namespace {

/// Run a shell command; a test failure (with the command) if it fails.
bool run(const std::string& command)
{
    const int status = std::system((command + " 2>&1").c_str());
    EXPECT_EQ(status, 0) << command;
    return status == 0;
}

bool installed(const std::string& program)
{
    return std::system(
               ("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

/// The pixels of a drawn image that are ink: alpha over one half for an
/// image of the lines alone on nothing, else dark on the white page.
testkit::Lines ink_of(const std::string& png)
{
    OIIO::ImageBuf image(png);
    EXPECT_TRUE(image.read()) << png << ": " << image.geterror();
    const OIIO::ImageSpec& spec = image.spec();
    testkit::Lines lines{{}, spec.width, spec.height};
    lines.on.resize(size_t(spec.width) * size_t(spec.height));
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x) {
            float p[4] = {1, 1, 1, 1};
            image.getpixel(x, y, p, 4);
            const bool ink = spec.nchannels == 4
                                 ? p[3] > 0.5f
                                 : (p[0] + p[1] + p[2]) / 3.0f < 0.5f;
            lines.on[size_t(y) * size_t(spec.width) + size_t(x)] = ink;
        }
    return lines;
}

std::string read_text(const std::string& path)
{
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

testkit::LineScore score(const testkit::Lines& lines,
                         const testkit::Lines& truth, const std::string& what,
                         int tolerance)
{
    EXPECT_EQ(lines.width, truth.width) << what;
    EXPECT_EQ(lines.height, truth.height) << what;
    const testkit::LineScore s = testkit::score_lines(
        lines.on, truth.on, lines.width, lines.height, tolerance);
    std::printf("%s: precision %.4f recall %.4f at %d px (%zu px, truth %zu "
                "px)\n",
                what.c_str(), s.precision, s.recall, tolerance, s.line_pixels,
                s.truth_pixels);
    return s;
}

class VectorScenes : public ::testing::TestWithParam<const char*> {};

} // namespace

TEST_P(VectorScenes, SvgAndPdfDrawTheLinesFreestyleDraws)
{
    const std::string scene = GetParam();
    const std::string input =
        std::string(COMICPASS_TESTDATA "/blender/") + scene + ".exr";
    const std::string svg = testkit::temp_path(scene + ".svg"),
                      pdf = testkit::temp_path(scene + ".pdf"),
                      svg_png = testkit::temp_path(scene + "_svg.png"),
                      pdf_png = testkit::temp_path(scene + "_pdf");
    testkit::render_passes_to(input, svg, {"outline"});
    testkit::render_passes_to(input, pdf, {"outline"});
    ASSERT_TRUE(run("xmllint --noout '" + svg + "'"));
    ASSERT_TRUE(run("rsvg-convert -o '" + svg_png + "' '" + svg + "'"));
    ASSERT_TRUE(
        run("pdftoppm -r 72 -png -singlefile '" + pdf + "' '" + pdf_png + "'"));
    const testkit::Lines drawn = ink_of(svg_png),
                         truth = testkit::freestyle_and_contact_lines(input);
    const testkit::LineScore at2 = score(drawn, truth, scene + " svg", 2);
    EXPECT_GE(at2.precision, 0.95);
    EXPECT_GE(at2.recall, 0.95);
    // poppler draws what librsvg draws.
    const testkit::LineScore same =
        score(ink_of(pdf_png + ".png"), drawn, scene + " pdf vs svg", 1);
    EXPECT_GE(same.precision, 0.99);
    EXPECT_GE(same.recall, 0.99);
    if (installed("inkscape")) {
        const std::string ink_png = testkit::temp_path(scene + "_inkscape.png");
        ASSERT_TRUE(run("inkscape --export-type=png --export-filename='" +
                        ink_png + "' '" + svg + "' >/dev/null"));
        const testkit::LineScore inkscape =
            score(ink_of(ink_png), drawn, scene + " inkscape vs librsvg", 1);
        EXPECT_GE(inkscape.precision, 0.99);
        EXPECT_GE(inkscape.recall, 0.99);
    }
}

INSTANTIATE_TEST_SUITE_P(VectorOutput, VectorScenes,
                         ::testing::Values("head", "interior", "railing",
                                           "crowd", "monkey", "figure"));

TEST(VectorOutput, FillsLieUnderTheLines)
{
    // The default look as SVG: its image is the frame without the
    // outline's lines, as a PNG of the other passes shows it.
    const std::string input = COMICPASS_TESTDATA "/blender/head.exr";
    const std::string svg = testkit::temp_path("head_look.svg"),
                      drawn = testkit::temp_path("head_look_svg.png"),
                      fills = testkit::temp_path("head_fills.png");
    testkit::render_passes_to(input, svg, Plan::default_passes());
    std::vector<std::string> without_lines;
    for (const std::string& pass : Plan::default_passes())
        if (pass != "outline")
            without_lines.push_back(pass);
    testkit::render_passes_to(input, fills, without_lines);
    ASSERT_TRUE(run("rsvg-convert -o '" + drawn + "' '" + svg + "'"));
    OIIO::ImageBuf a(drawn), b(fills);
    ASSERT_TRUE(a.read() && b.read());
    ASSERT_EQ(a.spec().width, b.spec().width);
    size_t close = 0, inked = 0, pixels = 0;
    for (int y = 0; y < a.spec().height; ++y)
        for (int x = 0; x < a.spec().width; ++x) {
            float pa[4] = {}, pb[4] = {};
            a.getpixel(x, y, pa, 4);
            b.getpixel(x, y, pb, 4);
            float diff = 0;
            for (int c = 0; c < 3; ++c)
                diff = std::max(diff, std::abs(pa[c] - pb[c]));
            ++pixels;
            close += diff <= 2.5f / 255.0f;
            inked += (pa[0] + pa[1] + pa[2]) < 0.3f &&
                     (pb[0] + pb[1] + pb[2]) > 0.9f;
        }
    std::printf("%zu of %zu pixels as the fills, %zu inked over light fills\n",
                close, pixels, inked);
    // Everywhere but under the lines.
    EXPECT_GE(double(close) / double(pixels), 0.85);
    EXPECT_GT(inked, size_t(500));
}

TEST(VectorOutput, GroupsAreNamedByTheCryptomatte)
{
    const std::string input = COMICPASS_TESTDATA "/blender/shapes_index0.exr";
    const std::string svg = testkit::temp_path("shapes_index0.svg");
    testkit::render_passes_to(input, svg, {"outline"});
    const std::string text = read_text(svg);
    std::set<std::string> labels;
    const std::regex label(
        "<g id=\"object-[^\"]*\" inkscape:groupmode=\"layer\" "
        "inkscape:label=\"([^\"]*)\"");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), label);
         it != std::sregex_iterator(); ++it)
        labels.insert((*it)[1]);
    for (const std::string& name : labels)
        std::printf("group %s\n", name.c_str());
    for (const char* name : {"ball", "box", "ring", "pole.1", "floor"})
        EXPECT_TRUE(labels.count(name)) << name;
    EXPECT_EQ(text.find("<image"), std::string::npos)
        << "the outline alone: no image under its lines";
    EXPECT_NE(text.find("class=\"silhouette\""), std::string::npos);
}

TEST(VectorOutput, BrushedStrokesShapeTheSvgToo)
{
    // outline.style=strokes gives the SVG's strokes the brush's widths;
    // with no pressure and no narrowing they are the plain strokes.
    const std::string input = COMICPASS_TESTDATA "/blender/head.exr";
    const std::string plain = testkit::temp_path("head_plain.svg"),
                      brushed = testkit::temp_path("head_brushed.svg"),
                      flat = testkit::temp_path("head_flat_brush.svg");
    testkit::render_passes_to(input, plain, {"outline"});
    testkit::render_passes_to(input, brushed, {"outline"},
                              {{"outline.style", "strokes"}});
    testkit::render_passes_to(input, flat, {"outline"},
                              {{"outline.style", "strokes"},
                               {"stroke.pressure", "0"},
                               {"stroke.curvature_weight", "0"}});
    ASSERT_TRUE(run("xmllint --noout '" + brushed + "'"));
    EXPECT_NE(read_text(brushed), read_text(plain));
    EXPECT_EQ(read_text(flat), read_text(plain));
}
