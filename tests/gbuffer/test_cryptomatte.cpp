// comicpass tests: Cryptomatte layers as object IDs.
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

TEST(Cryptomatte, CryptomatteRankZeroIsTheIdBitForBit)
{
    // Cryptomatte's IDs are hashes spread over the whole float range; a
    // clamp to +-1e30 merged 30 of the 249 here. Each matte's rank-0 ID
    // must come through with its exact bits.
    const std::string path =
        COMICPASS_TESTDATA "/external/crypto_multichannel.exr";
    OIIO::ImageBuf raw(path);
    ASSERT_TRUE(raw.read(0, 0, true, OIIO::TypeFloat));
    std::set<uint32_t> distinct;
    for (const char* matte :
         {"crypto_asset", "crypto_material", "crypto_object"}) {
        const std::string channel = std::string(matte) + "00.R";
        GBufferFile file = GBufferFile::open(path);
        const AovMapping m = file.map_aovs({"", {{Role::ObjectId, channel}}});
        const GBuffer gb = decode(file, m, {Role::ObjectId});
        const int c = raw.spec().channelindex(channel);
        ASSERT_GE(c, 0) << channel;
        size_t differ = 0;
        for (int y = 0; y < raw.spec().height; ++y)
            for (int x = 0; x < raw.spec().width; ++x) {
                const float expected = raw.getchannel(x, y, 0, c);
                const float got = *gb.at(Role::ObjectId, x, y);
                uint32_t a, b;
                std::memcpy(&a, &expected, 4);
                std::memcpy(&b, &got, 4);
                differ += a != b;
                distinct.insert(b);
            }
        EXPECT_EQ(differ, 0u) << channel;
    }
    EXPECT_GE(distinct.size(), 249u);
}

TEST(Cryptomatte, CryptomatteStandsInForMissingIndexPasses)
{
    GBufferFile arnold = GBufferFile::open(
        COMICPASS_TESTDATA "/external/capi_arnold_three_crypto.exr");
    const AovMapping m = arnold.map_aovs({});
    ASSERT_TRUE(m.has(Role::ObjectId));
    ASSERT_TRUE(m.has(Role::MaterialId));
    EXPECT_EQ(m[Role::ObjectId]->cryptomatte, "crypto_object");
    EXPECT_EQ(arnold.channels()[size_t(m[Role::ObjectId]->channels[0])].name,
              "crypto_object00.R");
    EXPECT_EQ(m[Role::MaterialId]->cryptomatte, "crypto_material");
    EXPECT_TRUE(m.warnings.empty());
    // Stored as half, the hashes are gone: not used, and said so.
    GBufferFile half = GBufferFile::open(
        COMICPASS_TESTDATA
        "/external/capi_karma_cpu_solaris_one_crypto_16bit.exr");
    const AovMapping h = half.map_aovs({});
    EXPECT_FALSE(h.has(Role::ObjectId));
    ASSERT_EQ(h.warnings.size(), 1u);
    EXPECT_NE(h.warnings[0].find("16-bit"), std::string::npos);
    // An index pass, where there is one, wins.
    GBufferFile blender =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/shapes.exr");
    EXPECT_TRUE(blender.map_aovs({})[Role::ObjectId]->cryptomatte.empty());
}
