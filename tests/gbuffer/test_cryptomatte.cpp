// comicpass tests: Cryptomatte layers as object IDs, their hashes and
// manifests (in the header or a sidecar), on a Blender frame with object,
// material and asset mattes and the third-party Cryptomatte samples.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sys/stat.h>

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

#include "gbuffer/cryptomatte.h"
#include "gbuffer/gbuffer_file.h"
#include "gbuffer/index_probe.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

namespace {

const std::string shapes_crypto =
    COMICPASS_TESTDATA "/blender/shapes_crypto.exr";

// A path in a folder of this file's own, so that a sidecar is looked for
// where no test left one.
std::string scratch(const std::string& name)
{
    const auto dir =
        std::filesystem::temp_directory_path() / "comicpass_crypto";
    std::filesystem::create_directories(dir);
    return (dir / name).string();
}

} // namespace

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

TEST(Cryptomatte, AMatteNamedByTheUserGivesObjectIdsWhenNoneIsNamedForThem)
{
    // Arnold's test file whose only matte is "special_chars", as V-Ray's
    // uCryptoWildcard would be.
    GBufferFile file = GBufferFile::open(COMICPASS_TESTDATA
                                         "/external/crypto_special_chars.exr");
    const AovMapping m = file.map_aovs({});
    ASSERT_TRUE(m.has(Role::ObjectId));
    EXPECT_EQ(m[Role::ObjectId]->cryptomatte, "special_chars");
    EXPECT_EQ(file.channels()[size_t(m[Role::ObjectId]->channels[0])].name,
              "special_chars00.red");
    EXPECT_NE(m[Role::ObjectId]->cryptomatte_reason.find(
                  "no Cryptomatte named for objects, assets or materials"),
              std::string::npos);
    EXPECT_FALSE(m.has(Role::MaterialId));
    ASSERT_EQ(m.warnings.size(), 1u);
    EXPECT_NE(m.warnings[0].find("Cryptomatte 'special_chars' is named for "
                                 "neither objects, assets nor materials"),
              std::string::npos)
        << m.warnings[0];
    // Where a matte is named for an ID role, a user-named one is not used:
    // Arnold's asset matte alone gives the object IDs.
    GBufferFile asset = GBufferFile::open(
        COMICPASS_TESTDATA "/external/crypto_sidecar_manifest.exr");
    const AovMapping a = asset.map_aovs({});
    ASSERT_TRUE(a.has(Role::ObjectId));
    EXPECT_EQ(a[Role::ObjectId]->cryptomatte, "crypto_asset");
    EXPECT_TRUE(a.warnings.empty());
    EXPECT_EQ(a[Role::ObjectId]->cryptomatte_reason,
              "the file has no index pass");
}

TEST(Cryptomatte, IndexPassesAreProbedFromTheMiddleOut)
{
    // Eight rows spread down the frame (13, 40, ..., 202 of 216), the
    // nearest its middle row (107) first: the rows that end the probe,
    // where the objects are, come sooner.
    EXPECT_EQ(index_probe_rows(Region(0, 384, 0, 216)),
              (std::vector<int>{94, 121, 67, 148, 40, 175, 13, 202}));
    // Every row of a window shorter than eight.
    EXPECT_EQ(index_probe_rows(Region(0, 4, 10, 13)),
              (std::vector<int>{11, 10, 12}));
}

TEST(Cryptomatte, AnIndexPassLeftAtZeroGivesWayToTheCryptomatte)
{
    // Blender, Object and Material Index passes on, every pass index left
    // at 0, Cryptomatte on: the index passes hold no edge.
    GBufferFile file =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/shapes_index0.exr");
    const AovMapping m = file.map_aovs({});
    ASSERT_TRUE(m.has(Role::ObjectId));
    ASSERT_TRUE(m.has(Role::MaterialId));
    EXPECT_EQ(m[Role::ObjectId]->cryptomatte, "ViewLayer.CryptoObject");
    EXPECT_EQ(m[Role::MaterialId]->cryptomatte, "ViewLayer.CryptoMaterial");
    ASSERT_EQ(m.warnings.size(), 2u);
    EXPECT_EQ(m.warnings[0],
              "ViewLayer.IndexOB.X is 0 on every row probed (8 across the "
              "frame), as when every pass index is left at 0, so it carries "
              "no edge; using Cryptomatte 'ViewLayer.CryptoObject' for "
              "object_id instead");
    // The same scene with pass indices set keeps its index passes.
    GBufferFile set =
        GBufferFile::open(COMICPASS_TESTDATA "/blender/shapes_crypto.exr");
    const AovMapping s = set.map_aovs({});
    EXPECT_TRUE(s[Role::ObjectId]->cryptomatte.empty());
    EXPECT_TRUE(s.warnings.empty());
    // --aov is the user's choice: not probed.
    const AovMapping forced =
        file.map_aovs({"", {{Role::ObjectId, "ViewLayer.IndexOB.X"}}});
    EXPECT_TRUE(forced[Role::ObjectId]->cryptomatte.empty());
}

TEST(Cryptomatte, IndexIdsAreWholeNumbersAndValuesBetweenAreUnknown)
{
    std::vector<float> ids = {0.99999994f, 3.08f, 2.5f, -0.04f, 7.0f, 1.7f};
    round_index_ids(ids.data(), ids.size());
    EXPECT_EQ(ids[0], 1.0f);
    EXPECT_EQ(ids[1], 3.0f);
    EXPECT_TRUE(std::isnan(ids[2]));
    EXPECT_EQ(ids[3], 0.0f);
    EXPECT_EQ(ids[4], 7.0f);
    EXPECT_TRUE(std::isnan(ids[5]));
    // Bit for bit what rounding with nearbyint() gives: halves, signed
    // zeros, large and non-finite values, and a spread of others (an odd
    // count, so the last few take the short way).
    std::vector<float> values = {
        0.5f,      1.5f,   2.5f,        -0.5f,      -1.5f, -0.0f,  0.0f,
        0.05f,     -0.05f, 8388607.5f,  8388608.0f, 1e10f, -1e10f, INFINITY,
        -INFINITY, NAN,    16777215.0f, 4.9f,       -3.1f, 1e-30f, 2.5000002f};
    for (int i = 0; i < 4000; ++i)
        values.push_back(float(i - 2000) * 0.0137f);
    std::vector<float> rounded = values;
    round_index_ids(rounded.data(), rounded.size());
    for (size_t i = 0; i < values.size(); ++i) {
        const float whole = std::nearbyint(values[i]);
        const float expected = std::fabs(values[i] - whole) <= 0.1f
                                   ? whole
                                   : std::numeric_limits<float>::quiet_NaN();
        if (std::isnan(expected))
            EXPECT_TRUE(std::isnan(rounded[i])) << values[i];
        else
            EXPECT_EQ(std::memcmp(&rounded[i], &expected, sizeof(float)), 0)
                << values[i] << " -> " << rounded[i];
    }
}

TEST(Cryptomatte, EveryManifestNameHashesToItsId)
{
    // The manifests of six renderers' files (Blender, Arnold, Karma, the
    // Cryptomatte samples, one in a sidecar file, UTF-8 and quotes in
    // names) list each name's ID: MurmurHash3 of the name must give it.
    size_t checked = 0;
    for (const std::string& path :
         {shapes_crypto,
          std::string(COMICPASS_TESTDATA "/external/crypto_multichannel.exr"),
          std::string(COMICPASS_TESTDATA "/external/crypto_special_chars.exr"),
          std::string(COMICPASS_TESTDATA
                      "/external/crypto_sidecar_manifest.exr"),
          std::string(COMICPASS_TESTDATA
                      "/external/capi_arnold_three_crypto.exr"),
          std::string(COMICPASS_TESTDATA
                      "/external/capi_karma_cpu_solaris_one_crypto.exr")}) {
        GBufferFile file = GBufferFile::open(path);
        const AovMapping mapping = file.map_aovs({});
        ASSERT_FALSE(mapping.cryptomattes.empty()) << path;
        for (const Cryptomatte& matte : mapping.cryptomattes) {
            const CryptomatteManifest manifest =
                read_cryptomatte_manifest(matte, path);
            for (const auto& [name, id] : manifest.ids) {
                EXPECT_EQ(cryptomatte_hash(name), id)
                    << path << " " << matte.name << " '" << name << "'";
                ++checked;
            }
        }
    }
    EXPECT_GE(checked, 440u);
}

TEST(Cryptomatte, SidecarManifestIsReadBesideTheExr)
{
    const std::string path =
        COMICPASS_TESTDATA "/external/crypto_sidecar_manifest.exr";
    GBufferFile file = GBufferFile::open(path);
    const AovMapping mapping = file.map_aovs({});
    ASSERT_EQ(mapping.cryptomattes.size(), 1u);
    const CryptomatteManifest manifest =
        read_cryptomatte_manifest(mapping.cryptomattes[0], path);
    EXPECT_EQ(manifest.ids.size(), 8u);
    EXPECT_NE(manifest.source.find("sidecar_manifest.crypto_asset.json"),
              std::string::npos);
    // Elsewhere, the sidecar is missing: the message says where it looked.
    Cryptomatte moved = mapping.cryptomattes[0];
    const std::string msg = error_of(
        [&] { read_cryptomatte_manifest(moved, scratch("copied.exr")); });
    EXPECT_NE(msg.find("sidecar file 'sidecar_manifest.crypto_asset.json'"),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find(scratch("sidecar_manifest.crypto_asset.json")),
              std::string::npos)
        << msg;
}

// A sidecar is read only beside the image: not by an absolute path, not
// out of its folder, not from a FIFO (which would block), a device (which
// would never end), a folder or a file over 64 MB. Each is ignored, saying
// why and naming the attribute; a sidecar in a folder below is read.
TEST(Cryptomatte, SidecarsAreConfinedToTheImagesFolder)
{
    const std::string path =
        COMICPASS_TESTDATA "/external/crypto_sidecar_manifest.exr";
    GBufferFile file = GBufferFile::open(path);
    const Cryptomatte matte = file.map_aovs({}).cryptomattes.at(0);
    const std::string folder = scratch("sidecars");
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder + "/below");
    std::filesystem::copy_file(COMICPASS_TESTDATA
                               "/external/sidecar_manifest.crypto_asset.json",
                               folder + "/below/manifest.json");
    ASSERT_EQ(::mkfifo((folder + "/fifo.json").c_str(), 0600), 0);
    std::filesystem::create_symlink("/dev/zero", folder + "/zero.json");
    std::filesystem::create_directory(folder + "/folder.json");
    std::filesystem::resize_file(
        (std::ofstream(folder + "/huge.json"), folder + "/huge.json"),
        max_manifest_bytes + 1);
    const std::pair<const char*, const char*> refused[] = {
        {"/etc/passwd", "it is an absolute path"},
        {"../../../../etc/passwd", "it leads out of the image's folder ('..')"},
        {"below/../../x.json", "it leads out of the image's folder ('..')"},
        {"fifo.json", "it is a FIFO, not a regular file"},
        {"zero.json", "it is a device, not a regular file"},
        {"folder.json", "it is a folder, not a regular file"},
        {"huge.json", "it holds 67108865 bytes; a manifest may hold at most "
                      "64 MB"},
    };
    for (const auto& [name, why] : refused) {
        Cryptomatte hostile = matte;
        hostile.manifest_file = name;
        const CryptomatteManifest m =
            read_cryptomatte_manifest(hostile, folder + "/image.exr");
        EXPECT_TRUE(m.ids.empty()) << name;
        EXPECT_EQ(m.ignored,
                  std::string("the sidecar manifest '") + name +
                      "' (cryptomatte/28322e9/manif_file) is not read: " + why +
                      "; expected a file beside the image, as the "
                      "Cryptomatte specification has it");
    }
    Cryptomatte below = matte;
    below.manifest_file = "below/manifest.json";
    const CryptomatteManifest m =
        read_cryptomatte_manifest(below, folder + "/image.exr");
    EXPECT_EQ(m.ids.size(), 8u);
    EXPECT_EQ(m.ignored, "");
}

TEST(Cryptomatte, BadManifestsAreNamed)
{
    const auto msg = [](const char* json) {
        return error_of([&] { parse_cryptomatte_manifest(json, "f.exr: M"); });
    };
    EXPECT_NE(
        msg("{\"ring\": ").find("f.exr: M: the manifest is not valid JSON"),
        std::string::npos);
    EXPECT_NE(msg("[1, 2]").find("the manifest is a JSON array"),
              std::string::npos);
    EXPECT_NE(msg("{\"ring\": 12}").find("the ID of 'ring' is 12"),
              std::string::npos);
    EXPECT_NE(msg("{\"ring\": \"95zz\"}").find("the ID of 'ring' is \"95zz\""),
              std::string::npos);
    EXPECT_NE(msg("{\"ring\": \"1956d4cbd\"}").find("expected a JSON object"),
              std::string::npos);
    EXPECT_EQ(parse_cryptomatte_manifest("{\"ring\": \"956d4cbd\"}", "x")
                  .ids.at(0)
                  .second,
              0x956d4cbdu);
}
