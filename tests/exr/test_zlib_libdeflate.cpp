// comicpass tests: the libdeflate zlib calls the tool ships
// (exr/zlib_libdeflate.cpp) behave as zlib's, result codes included.
#include <dlfcn.h>

#include <cstdint>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zlib.h>

#include "exr/zip.h"

namespace {

using Uncompress = int (*)(Bytef*, uLongf*, const Bytef*, uLong);

Uncompress zlib_uncompress()
{
    return reinterpret_cast<Uncompress>(dlsym(RTLD_NEXT, "uncompress"));
}

std::vector<Bytef> sample_bytes(size_t n)
{
    std::mt19937 rng(7);
    std::vector<Bytef> v(n);
    for (size_t i = 0; i < n; ++i)
        v[i] = Bytef((i / 7) % 13 + (rng() % 4 == 0 ? rng() % 256 : 0));
    return v;
}

struct Result {
    int code;
    uLongf length;
    std::vector<Bytef> bytes;
};

Result run(Uncompress f, const std::vector<Bytef>& packed, size_t packed_n,
           size_t room)
{
    Result r{0, uLongf(room), std::vector<Bytef>(room + 1, 0xee)};
    r.code = f(r.bytes.data(), &r.length, packed.data(), uLong(packed_n));
    return r;
}

} // namespace

TEST(ZlibLibdeflate, TheExecutablesCallsAreLibdeflatesAndAnswerAsZlib)
{
    const Uncompress zlib = zlib_uncompress();
    ASSERT_NE(zlib, nullptr);
    // The process's uncompress is ours, not zlib's.
    ASSERT_NE(reinterpret_cast<void*>(&uncompress),
              reinterpret_cast<void*>(zlib));
    const std::vector<Bytef> raw = sample_bytes(20000);
    std::vector<Bytef> packed(compressBound(uLong(raw.size())));
    uLongf packed_n = uLongf(packed.size());
    ASSERT_EQ(
        compress2(packed.data(), &packed_n, raw.data(), uLong(raw.size()), 6),
        Z_OK);
    // compress2 gives a stream zlib reads back.
    const Result back = run(zlib, packed, packed_n, raw.size());
    ASSERT_EQ(back.code, Z_OK);
    ASSERT_EQ(back.length, raw.size());
    EXPECT_TRUE(std::equal(raw.begin(), raw.end(), back.bytes.begin()));

    // Whole, cut short at every length (the trailer, the last block, the
    // middle), with too little room, and with a damaged byte: the same
    // code, length and bytes as zlib's.
    std::vector<std::pair<size_t, size_t>> cases; // (packed bytes, room)
    for (size_t cut = 0; cut <= 12; ++cut)
        cases.emplace_back(packed_n - cut, raw.size());
    cases.emplace_back(packed_n / 2, raw.size());
    cases.emplace_back(2, raw.size());
    cases.emplace_back(packed_n, raw.size() - 1);
    cases.emplace_back(packed_n, raw.size() + 100);
    cases.emplace_back(packed_n - 3, raw.size() - 1);
    for (const auto& [n, room] : cases) {
        const Result ours = run(&uncompress, packed, n, room);
        const Result theirs = run(zlib, packed, n, room);
        EXPECT_EQ(ours.code, theirs.code)
            << n << " of " << packed_n << " bytes, room " << room;
        if (ours.code == Z_OK) {
            EXPECT_EQ(ours.length, theirs.length);
            EXPECT_EQ(ours.bytes, theirs.bytes);
        }
    }
    std::vector<Bytef> damaged = packed;
    damaged[packed_n / 3] ^= 0x5a;
    EXPECT_EQ(run(&uncompress, damaged, packed_n, raw.size()).code,
              run(zlib, damaged, packed_n, raw.size()).code);
}

TEST(ZlibFromLibdeflate, CompressorsInPooledMemoryRoundTripOnEveryThread)
{
    // The CLI gives libdeflate plane memory before anything compresses;
    // each new thread then allocates its compressor from it.
    comicpass::give_libdeflate_pooled_memory();
    const std::vector<Bytef> raw = sample_bytes(200000);
    std::vector<int> ok(3, 0);
    std::vector<std::thread> threads;
    for (size_t t = 0; t < ok.size(); ++t)
        threads.emplace_back([&, t] {
            uLongf packed_n = compressBound(uLong(raw.size()));
            std::vector<Bytef> packed(packed_n);
            std::vector<Bytef> back(raw.size());
            uLongf back_n = uLongf(back.size());
            ok[t] = compress2(packed.data(), &packed_n, raw.data(),
                              uLong(raw.size()), int(4 + t)) == Z_OK &&
                    uncompress(back.data(), &back_n, packed.data(), packed_n) ==
                        Z_OK &&
                    back == raw;
        });
    for (std::thread& t : threads)
        t.join();
    EXPECT_EQ(ok, std::vector<int>(ok.size(), 1));
}
