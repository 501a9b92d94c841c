// comicpass tests: OpenEXR's ZIP filter undone 16 bytes at a time gives the
// bytes OpenEXR's own byte loops give, at every size and every alignment.
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "exr/zip.h"

namespace {

// OpenEXR 3.1's two passes (internal_zip.c): the running sum of the
// biased differences, then the two halves interleaved.
std::vector<uint8_t> openexr_unfilter(std::vector<uint8_t> t)
{
    for (size_t i = 1; i < t.size(); ++i)
        t[i] = uint8_t(t[i - 1] + t[i] - 128);
    std::vector<uint8_t> out(t.size());
    const size_t half = (t.size() + 1) / 2;
    for (size_t i = 0, a = 0, b = half; i < t.size(); ++i)
        out[i] = (i % 2 == 0) ? t[a++] : t[b++];
    return out;
}

} // namespace

TEST(ExrZip, UnfilterMatchesOpenExrAtEverySize)
{
    std::mt19937 rng(7);
    std::vector<size_t> sizes;
    for (size_t n = 0; n <= 130; ++n)
        sizes.push_back(n);
    for (size_t n : {1023u, 1024u, 1025u, 65535u, 200001u})
        sizes.push_back(n);
    for (size_t n : sizes) {
        std::vector<uint8_t> in(n);
        for (uint8_t& b : in)
            b = uint8_t(rng());
        // Unaligned on both sides: the filter reads and writes at any
        // offset.
        std::vector<uint8_t> src(n + 1), dst(n + 3, 0xab);
        std::copy(in.begin(), in.end(), src.begin() + 1);
        comicpass::undo_exr_zip_filter(src.data() + 1, n, dst.data() + 3);
        const std::vector<uint8_t> want = openexr_unfilter(in);
        ASSERT_EQ(std::vector<uint8_t>(dst.begin() + 3, dst.end()), want)
            << "size " << n;
        EXPECT_EQ(dst[2], 0xab) << "wrote before the output, size " << n;
    }
}

TEST(ExrZip, ConstantImageRoundTrips)
{
    // A flat region filters to 128s after its first byte: the worst case
    // for a carry between 16-byte blocks is every byte the same.
    std::vector<uint8_t> filtered(4099, 128);
    filtered[0] = 200;
    std::vector<uint8_t> out(filtered.size());
    comicpass::undo_exr_zip_filter(filtered.data(), filtered.size(),
                                   out.data());
    for (uint8_t b : out)
        ASSERT_EQ(b, 200);
}

TEST(ExrZip, RangesTakenAndSkippedGiveTheSameBytes)
{
    // A reader that wants a few channels of each line takes their ranges
    // and skips the rest: every range taken holds what the whole unfilter
    // puts there, whatever was skipped before it.
    std::mt19937 rng(11);
    for (size_t n : {0u, 2u, 31u, 64u, 1000u, 4097u, 65536u, 200001u}) {
        std::vector<uint8_t> in(n);
        for (uint8_t& b : in)
            b = uint8_t(rng());
        const std::vector<uint8_t> want = openexr_unfilter(in);
        comicpass::ZipUnfilter unfilter(in.data(), n);
        std::vector<uint8_t> got(n + 1, 0xab);
        std::vector<bool> taken(n, false);
        size_t pos = 0;
        while (pos < n) {
            size_t len = 2 * (size_t(rng()) % 40);
            if (len == 0 || pos + len > n)
                len = n - pos; // the last range may be odd
            if (rng() % 2) {
                unfilter.take(len, got.data() + pos);
                std::fill(taken.begin() + long(pos),
                          taken.begin() + long(pos + len), true);
            } else {
                unfilter.skip(len);
            }
            pos += len;
        }
        for (size_t i = 0; i < n; ++i)
            if (taken[i])
                ASSERT_EQ(got[i], want[i]) << "size " << n << " byte " << i;
            else
                ASSERT_EQ(got[i], 0xab) << "skipped byte written, " << i;
        EXPECT_EQ(got[n], 0xab) << "wrote past the end, size " << n;
    }
}
