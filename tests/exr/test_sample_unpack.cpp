// comicpass tests: the reader's sample kernels give the bits of a value at
// a time decode, for every half, in every lane and tail, consecutive or
// interleaved.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "exr/sample_unpack.h"
#include "util/luminance.h"

namespace {

namespace unpack = comicpass::unpack;

// What a pass may see of a decoded half: NaN as 0, an infinity as
// +-1e30 (data) or +-FLT_MAX (identifiers), every other half exactly.
float reference(uint16_t bits, bool id)
{
    Imath::half h;
    h.setBits(bits);
    const float v = float(h);
    if (std::isnan(v))
        return 0.0f;
    if (std::isinf(v))
        return std::copysign(id ? FLT_MAX : 1e30f, v);
    return v;
}

uint32_t float_bits(float v)
{
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    return bits;
}

// Every half bit pattern, shuffled, so each lands in every lane.
std::vector<uint16_t> all_halves()
{
    std::vector<uint16_t> values(65536);
    for (size_t i = 0; i < values.size(); ++i)
        values[i] = uint16_t(i);
    std::shuffle(values.begin(), values.end(), std::mt19937(3));
    return values;
}

// Component c of pixel i of `channels` runs: the runs are consecutive
// halves (stride 2), or pixel-interleaved with another channel between
// (stride 2 * (channels + 1)), as a block from OpenEXR's C++ library is.
struct Channels {
    std::vector<unsigned char> bytes;
    const unsigned char* runs[3] = {};
    size_t stride = 2;
    uint16_t at(int c, size_t i) const
    {
        uint16_t bits;
        std::memcpy(&bits, runs[c] + i * stride, sizeof bits);
        return bits;
    }
};

Channels make_channels(const std::vector<uint16_t>& values, int channels,
                       size_t n, bool interleaved)
{
    Channels ch;
    const size_t per_pixel = interleaved ? size_t(channels) + 1 : 1;
    ch.bytes.resize(2 * (n * per_pixel * size_t(channels) + 1));
    ch.stride = interleaved ? 2 * per_pixel : 2;
    size_t k = 0;
    for (int c = 0; c < channels; ++c) {
        // +1 byte: the runs start on odd addresses too.
        unsigned char* base = ch.bytes.data() + 1 +
                              (interleaved ? 2 * size_t(c) : 2 * n * size_t(c));
        ch.runs[c] = base;
        for (size_t i = 0; i < n; ++i, ++k) {
            const uint16_t v = values[k % values.size()];
            std::memcpy(base + i * ch.stride, &v, sizeof v);
        }
    }
    return ch;
}

const std::vector<size_t> lengths = {0,  1,  7,  8,  9,
                                     15, 16, 17, 23, 65536 / 3 + 5};

} // namespace

TEST(SampleUnpack, HalvesToFloatsAreTheValuesDecodedOneAtATime)
{
    const std::vector<uint16_t> values = all_halves();
    for (bool interleaved : {false, true})
        for (int channels = 1; channels <= 3; ++channels)
            for (size_t n : lengths)
                for (bool id : {false, true}) {
                    const Channels ch =
                        make_channels(values, channels, n, interleaved);
                    std::vector<float> got(n * size_t(channels) + 1, -7.0f);
                    unpack::halves_to_floats(ch.runs, ch.stride, channels,
                                             got.data(), n, id);
                    for (size_t i = 0; i < n; ++i)
                        for (int c = 0; c < channels; ++c)
                            ASSERT_EQ(
                                float_bits(
                                    got[i * size_t(channels) + size_t(c)]),
                                float_bits(reference(ch.at(c, i), id)))
                                << "half 0x" << std::hex << ch.at(c, i)
                                << std::dec << ", pixel " << i << " of " << n
                                << ", component " << c << " of " << channels
                                << (interleaved ? ", interleaved" : "")
                                << (id ? ", id" : "");
                    EXPECT_EQ(got.back(), -7.0f) << "wrote past the pixels";
                }
}

TEST(SampleUnpack, HalvesToHalvesAreTheDecodedValuesStoredAsHalf)
{
    const std::vector<uint16_t> values = all_halves();
    for (bool interleaved : {false, true})
        for (int channels = 1; channels <= 3; ++channels)
            for (size_t n : lengths) {
                const Channels ch =
                    make_channels(values, channels, n, interleaved);
                std::vector<Imath::half> got(n * size_t(channels) + 1);
                got.back().setBits(0x1234);
                unpack::halves_to_halves(ch.runs, ch.stride, channels,
                                         got.data(), n);
                for (size_t i = 0; i < n; ++i)
                    for (int c = 0; c < channels; ++c)
                        ASSERT_EQ(
                            got[i * size_t(channels) + size_t(c)].bits(),
                            Imath::half(reference(ch.at(c, i), false)).bits())
                            << "half 0x" << std::hex << ch.at(c, i) << std::dec
                            << ", pixel " << i << " of " << n << ", component "
                            << c << " of " << channels;
                EXPECT_EQ(got.back().bits(), 0x1234) << "wrote past the pixels";
            }
}

TEST(SampleUnpack, LuminanceIsTheDecodedValuesLuminance)
{
    const std::vector<uint16_t> values = all_halves();
    for (bool interleaved : {false, true})
        for (size_t n : lengths) {
            const Channels ch = make_channels(values, 3, n, interleaved);
            std::vector<float> got(n + 1, -7.0f);
            unpack::halves_to_luminance(ch.runs, ch.stride, got.data(), n);
            for (size_t i = 0; i < n; ++i)
                ASSERT_EQ(float_bits(got[i]),
                          float_bits(comicpass::luminance(
                              reference(ch.at(0, i), false),
                              reference(ch.at(1, i), false),
                              reference(ch.at(2, i), false))))
                    << "pixel " << i << " of " << n;
            EXPECT_EQ(got.back(), -7.0f) << "wrote past the pixels";
        }
}

TEST(SampleUnpack, DecodedChannelsAreStridedAndSanitised)
{
    // One channel of consecutive halves into every third float (a
    // component of an interleaved plane), as data and as identifiers.
    const std::vector<uint16_t> values = all_halves();
    for (size_t n : lengths)
        for (bool id : {false, true}) {
            const Channels ch = make_channels(values, 1, n, false);
            std::vector<float> got(3 * n + 1, -7.0f);
            unpack::decode_channel(ch.runs[0], comicpass::SampleType::Half, 2,
                                   got.data(), 3, n, id);
            for (size_t i = 0; i < n; ++i) {
                ASSERT_EQ(float_bits(got[3 * i]),
                          float_bits(reference(ch.at(0, i), id)))
                    << "pixel " << i << " of " << n << (id ? ", id" : "");
                ASSERT_EQ(got[3 * i + 1], -7.0f) << "wrote between components";
            }
        }
}

TEST(SampleUnpack, DecodedFloatChannelsAreStridedAndSanitised)
{
    // Floats, eight at a time where the CPU can: NaN becomes 0 and the
    // values beyond the limit (1e30 for data, FLT_MAX for identifiers) the
    // limit, every other value its own bits, into every plane stride.
    std::vector<float> values = {
        0.0f,     -0.0f,   1.0f,     -1.0f,    1e30f,     -1e30f, 1.5e30f,
        -1.5e30f, FLT_MAX, -FLT_MAX, INFINITY, -INFINITY, NAN,    -NAN,
        FLT_MIN,  1e-40f,  -1e-40f,  0.5f,     3.0e38f,   -2.5f};
    std::mt19937 random(7);
    std::uniform_int_distribution<uint32_t> bits;
    while (values.size() < 301) {
        const uint32_t b = bits(random);
        float v;
        std::memcpy(&v, &b, sizeof v);
        values.push_back(v);
    }
    for (size_t n :
         {size_t(0), size_t(7), size_t(8), size_t(19), values.size()})
        for (size_t stride : {size_t(1), size_t(3)})
            for (bool id : {false, true}) {
                std::vector<float> got(stride * n + 1, -7.0f);
                unpack::decode_channel(
                    reinterpret_cast<const unsigned char*>(values.data()),
                    comicpass::SampleType::Float, 4, got.data(), stride, n, id);
                const float limit = id ? FLT_MAX : 1e30f;
                for (size_t i = 0; i < n; ++i) {
                    const float v = values[i];
                    const float want =
                        std::isnan(v) ? 0.0f : std::clamp(v, -limit, limit);
                    ASSERT_EQ(float_bits(got[stride * i]), float_bits(want))
                        << "value " << i << " of " << n << ", stride " << stride
                        << (id ? ", id" : "");
                    if (stride > 1)
                        ASSERT_EQ(got[stride * i + 1], -7.0f)
                            << "wrote between components";
                }
                EXPECT_EQ(got.back(), -7.0f) << "wrote past the values";
            }
}

TEST(SampleUnpack, StoredHalvesRoundAsImath)
{
    // Every half's neighbourhood: the float itself and the floats just
    // above and below it and halfway to the next, where rounding to
    // nearest even decides; then random floats of every magnitude.
    std::vector<float> floats;
    for (uint32_t h = 0; h < 65536; ++h) {
        Imath::half half;
        half.setBits(uint16_t(h));
        const float v = float(half);
        if (std::isnan(v)) // never stored: decoding made it 0
            continue;
        floats.push_back(v);
        floats.push_back(std::nextafter(v, INFINITY));
        floats.push_back(std::nextafter(v, -INFINITY));
        Imath::half next;
        next.setBits(uint16_t(h + 1));
        if (std::isfinite(v) && std::isfinite(float(next)))
            floats.push_back(0.5f * (v + float(next)));
    }
    std::mt19937 rng(5);
    for (int i = 0; i < 100000; ++i) {
        const uint32_t bits = rng();
        float v;
        std::memcpy(&v, &bits, sizeof v);
        if (!std::isnan(v))
            floats.push_back(v);
    }
    std::vector<Imath::half> got(floats.size());
    unpack::store_halves(floats.data(), got.data(), floats.size());
    for (size_t i = 0; i < floats.size(); ++i)
        ASSERT_EQ(got[i].bits(), Imath::half(floats[i]).bits())
            << "float " << floats[i] << " (" << i << ")";
}
