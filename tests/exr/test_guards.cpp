// comicpass tests: the checks made on an EXR file's bytes and headers before
// any reader sees them.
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

TEST(ExrGuards, BytesInMemoryAreNeverReadPastTheirEnd)
{
    // A fuzzer find: chunk offsets pointing past the end of a file read
    // from memory (stdin) made OIIO 2.4's memory reader copy beyond its
    // buffer. It must be a clear error.
    std::ifstream in(COMICPASS_TESTDATA
                     "/../tests/fuzz/corpus/oiio-memreader-overread.exr",
                     std::ios::binary);
    const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                           std::istreambuf_iterator<char>());
    ASSERT_FALSE(bytes.empty());
    EXPECT_THROW(
        {
            GBufferFile file = GBufferFile::open_memory("<stdin>", bytes);
            const AovMapping m = file.map_aovs({});
            std::vector<Role> roles;
            for (Role r : all_roles())
                if (m.has(r))
                    roles.push_back(r);
            decode(file, m, roles);
        },
        Error);
}

TEST(ExrGuards, DeclaredAttributeSizesAreChecked)
{
    GBuffer src = render(sphere_scene(), 8, 8);
    write_exr(src, temp_path("sizes.exr"), {"blender"});
    std::ifstream in(temp_path("sizes.exr"), std::ios::binary);
    const std::vector<unsigned char> good((std::istreambuf_iterator<char>(in)),
                                          {});
    const char tag[] = "compression\0compression";
    const auto at = std::search(good.begin(), good.end(), tag,
                                tag + sizeof(tag)); // with the final NUL
    ASSERT_NE(at, good.end());
    const size_t size_at = size_t(at - good.begin()) + sizeof(tag);
    // The error opening `bytes` gives, or "opened".
    const auto error_of = [](const std::vector<unsigned char>& bytes) {
        try {
            GBufferFile::open_memory("<stdin>", bytes);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("opened");
    };
    const auto refused_with = [&](int32_t declared) {
        std::vector<unsigned char> bytes = good;
        std::memcpy(&bytes[size_at], &declared, sizeof(declared));
        return error_of(bytes);
    };
    EXPECT_EQ(refused_with(1), "opened");
    // Within the file but not a compression value's size: OpenEXR's C++
    // library would read one byte and go on, its Core library refuses.
    EXPECT_NE(refused_with(3).find(
                  "<stdin>: damaged EXR header: attribute 'compression' "
                  "(compression) declares 3 bytes; expected 1, the size "
                  "of a compression value"),
              std::string::npos);
    // More than the file has: refused before anything is allocated.
    EXPECT_NE(
        refused_with(0x70000000)
            .find("attribute 'compression' (compression) claims 1879048192 "
                  "bytes, but only"),
        std::string::npos);
    // A second dataWindow, shifted: OpenEXR's C++ library takes the last,
    // its Core library the first, so the frame would be decoded shifted.
    std::vector<unsigned char> twice = good;
    const char window[] = "dataWindow\0box2i\0\x10\0\0\0"
                          "\x04\0\0\0\0\0\0\0\x0b\0\0\0\x07\0\0\0";
    twice.insert(twice.begin() + std::ptrdiff_t(size_at - sizeof(tag)), window,
                 window + sizeof(window) - 1);
    const std::string twice_error = error_of(twice);
    EXPECT_NE(twice_error.find("<stdin>: damaged EXR header: part 0 has two "
                               "attributes named 'dataWindow'"),
              std::string::npos)
        << twice_error;
    // A channel list declaring a byte less than it has: OpenEXR's C++
    // library read it to its terminator and Core by its size, so the two
    // once read the attributes after it differently and the pixels were
    // decoded where the other reading put them. With Core the one parser
    // there is one reading: the attributes after the list are shifted by
    // that reading, and every chunk is checked against it, so the decode
    // refuses the file rather than placing a pixel anywhere else.
    const char list_tag[] = "channels\0chlist";
    const auto list_at = std::search(good.begin(), good.end(), list_tag,
                                     list_tag + sizeof(list_tag));
    ASSERT_NE(list_at, good.end());
    std::vector<unsigned char> short_list = good;
    unsigned char* list_size =
        &short_list[size_t(list_at - good.begin()) + sizeof(list_tag)];
    int32_t declared = 0;
    std::memcpy(&declared, list_size, sizeof(declared));
    --declared;
    std::memcpy(list_size, &declared, sizeof(declared));
    ASSERT_EQ(error_of(short_list), "opened");
    const auto decoded = [](const std::vector<unsigned char>& bytes) {
        const GBufferFile file = GBufferFile::open_memory("<stdin>", bytes);
        const AovMapping mapping = file.map_aovs({});
        std::vector<Role> roles;
        for (Role r : all_roles())
            if (mapping.has(r))
                roles.push_back(r);
        return testkit::decode(file, mapping, roles);
    };
    EXPECT_EQ(decoded(good).data_window(),
              GBufferFile::open_memory("<stdin>", good).part(0).data_window);
    try {
        decoded(short_list);
        ADD_FAILURE() << "a chunk laid out by another reading was decoded";
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::Input);
        EXPECT_NE(std::string(e.what()).find(
                      "<stdin>: could not decode rows 0..63 of part 0"),
                  std::string::npos)
            << e.what();
    }
}
