// comicpass tests: part headers: attributes by name, channels in OpenImageIO's
// order.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <comicpass/error.h>

#include "gbuffer/gbuffer_file.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(PartHeader, HeaderAttributesAreFoundInAnyCaseAndType)
{
    // Renderers disagree on case (worldToCamera, worldtocamera) and on
    // precision (m44f, m44d); OpenEXR's names are kept (capDate, owner).
    Imf::Header header(4, 2);
    Imath::M44d w2c;
    w2c.setTranslation(Imath::V3d(1.5, -2.0, 3.25));
    header.insert("worldtocamera", Imf::M44dAttribute(w2c));
    header.insert("Owner", Imf::StringAttribute("studio"));
    header.insert("multiView", Imf::StringVectorAttribute({"left", "right"}));
    header.insert("cryptomatte/abc/name", Imf::StringAttribute("CryptoObject"));
    const PartHeader part = PartHeader::from_exr(header);
    const std::optional<Imath::M44f> m = part.metadata.matrix("worldToCamera");
    ASSERT_TRUE(m.has_value());
    EXPECT_FLOAT_EQ((*m)[3][0], 1.5f);
    EXPECT_FLOAT_EQ((*m)[3][2], 3.25f);
    EXPECT_EQ(part.metadata.string("owner"), "studio");
    EXPECT_EQ(part.metadata.string("worldToCamera"), ""); // not a string
    EXPECT_FALSE(part.metadata.matrix("owner").has_value());
    EXPECT_EQ(part.metadata.string_list("multiview"),
              std::vector<std::string>({"left", "right"}));
    EXPECT_FALSE(part.metadata.chromaticities().has_value());
    EXPECT_EQ(part.data_window, Region(0, 4, 0, 2));
}

TEST(PartHeader, ChannelsComeInOpenImageIOsOrder)
{
    // By layer; within one, colour, alpha and depth first, then the rest by
    // name (as `oiiotool --info -v` lists this file's channels).
    Imf::Header header(2, 2);
    for (const char* name : {"A",         "B",
                             "G",         "R",
                             "Z",         "diffuse.B",
                             "diffuse.G", "diffuse.R",
                             "N.X",       "N.Y",
                             "N.Z",       "AO",
                             "diffuse.A", "diffuse.alpha",
                             "x.Red",     "a-b.R",
                             "a.R",       "P.Z",
                             "P.X",       "c.Y",
                             "c.X",       "d.A",
                             "d.X",       "e.Z",
                             "e.Depth",   "e.AA",
                             "g.real",    "g.Y",
                             "g.A"})
        header.channels().insert(name, Imf::Channel(Imf::HALF));
    std::vector<std::string> names;
    for (const PartHeader::Channel& c : PartHeader::from_exr(header).channels)
        names.push_back(c.name);
    EXPECT_EQ(names, std::vector<std::string>({"R",         "G",
                                               "B",         "A",
                                               "Z",         "AO",
                                               "N.X",       "N.Y",
                                               "N.Z",       "P.X",
                                               "P.Z",       "a-b.R",
                                               "a.R",       "c.X",
                                               "c.Y",       "d.A",
                                               "d.X",       "diffuse.R",
                                               "diffuse.G", "diffuse.B",
                                               "diffuse.A", "diffuse.alpha",
                                               "e.Z",       "e.Depth",
                                               "e.AA",      "g.Y",
                                               "g.real",    "g.A",
                                               "x.Red"}));
}
