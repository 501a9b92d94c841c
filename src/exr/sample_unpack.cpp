// comicpass: a chunk's samples into the G-buffer's planes.
//
// A decoded line holds each channel's values side by side; a plane holds
// each pixel's components side by side. On a half G-buffer that reordering
// and the half-to-float conversion cost more than the ZIP filter, a value
// at a time. Where the CPU has AVX2 and F16C (cpuid, with the OS saving
// the AVX registers), a role's components are converted 8 pixels at a time
// and interleaved in registers, and the scalar code below does the tails
// and every other CPU. Both give the same bits.
#include "exr/sample_unpack.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "util/cpu.h"
#include "util/luminance.h"

#if defined(__x86_64__)
#include <immintrin.h>
#define COMICPASS_X86 1
#else
#define COMICPASS_X86 0
#endif

namespace comicpass::unpack {

namespace {

// NaN becomes 0 and an infinity the largest value kept: +-1e30 for data
// (depth of the background stays far and finite), +-FLT_MAX for IDs, whose
// finite values all keep their bits.
constexpr float data_limit = 1e30f, id_limit = FLT_MAX;

inline float finite(float v, float limit)
{
    if (std::isnan(v))
        return 0.0f;
    return std::clamp(v, -limit, limit);
}

inline float decode_half(const unsigned char* src, float limit)
{
    uint16_t bits;
    std::memcpy(&bits, src, sizeof bits);
    Imath::half h;
    h.setBits(bits);
    return finite(float(h), limit);
}

inline uint16_t half_bits_as_is(const unsigned char* src)
{
    uint16_t bits;
    std::memcpy(&bits, src, sizeof bits);
    // NaN: every exponent bit set and a fraction.
    return (bits & 0x7fffu) > 0x7c00u ? 0 : bits;
}

template <class T>
void decode_run(const unsigned char* src, size_t pixel_bytes, float* dst,
                size_t stride, size_t n, bool id)
{
    for (size_t i = 0; i < n; ++i) {
        T v;
        std::memcpy(&v, src + i * pixel_bytes, sizeof(T));
        if constexpr (std::is_same_v<T, uint32_t>)
            dst[i * stride] = float(v); // IDs keep their value, not 0..1
        else
            dst[i * stride] = finite(float(v), id ? id_limit : data_limit);
    }
}

#if COMICPASS_X86
const bool avx2_f16c = cpu_has_avx2_f16c();

#define COMICPASS_AVX2 __attribute__((target("avx2,f16c")))

// NaN to 0 and the rest clamped to +-limit, as finite() does.
COMICPASS_AVX2 inline __m256 sanitise8(__m256 v, __m256 limit)
{
    v = _mm256_and_ps(v, _mm256_cmp_ps(v, v, _CMP_ORD_Q));
    const __m256 least = _mm256_sub_ps(_mm256_setzero_ps(), limit);
    return _mm256_min_ps(_mm256_max_ps(v, least), limit);
}

// Eight halves to floats, sanitised.
COMICPASS_AVX2 inline __m256 load8(const unsigned char* src, __m256 limit)
{
    return sanitise8(
        _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src))),
        limit);
}

// One channel of eight consecutive samples (halves or floats) into floats
// `stride` apart (a component of a plane), sanitised; returns how many it
// did, a multiple of 8.
template <bool halves>
COMICPASS_AVX2 size_t channel_strided(const unsigned char* src, float* dst,
                                      size_t stride, size_t n, float limit)
{
    const __m256 most = _mm256_set1_ps(limit);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 v =
            halves ? load8(src + 2 * i, most)
                   : sanitise8(_mm256_loadu_ps(
                                   reinterpret_cast<const float*>(src) + i),
                               most);
        if (stride == 1) {
            _mm256_storeu_ps(dst + i, v);
            continue;
        }
        alignas(32) float values[8];
        _mm256_store_ps(values, v);
        for (size_t k = 0; k < 8; ++k)
            dst[(i + k) * stride] = values[k];
    }
    return i;
}

// Eight values of x0 y0 z0 x1 ...: each lane's pixel from `pixel`, and its
// component y where `y_lanes` has its bit, z where `z_lanes` has.
template <int y_lanes, int z_lanes>
COMICPASS_AVX2 inline __m256 pick3(__m256 x, __m256 y, __m256 z, __m256i pixel)
{
    return _mm256_blend_ps(_mm256_blend_ps(_mm256_permutevar8x32_ps(x, pixel),
                                           _mm256_permutevar8x32_ps(y, pixel),
                                           y_lanes),
                           _mm256_permutevar8x32_ps(z, pixel), z_lanes);
}

// Returns how many pixels it did, a multiple of 8.
COMICPASS_AVX2 size_t floats_avx2(const unsigned char* const* src, int channels,
                                  float* dst, size_t n, float limit)
{
    const __m256 most = _mm256_set1_ps(limit);
    size_t i = 0;
    if (channels == 1)
        return channel_strided<true>(src[0], dst, 1, n, limit);
    if (channels == 2) {
        for (; i + 8 <= n; i += 8) {
            const __m256 x = load8(src[0] + 2 * i, most),
                         y = load8(src[1] + 2 * i, most);
            // x0 y0 x1 y1 | x4 y4 x5 y5 and x2 y2 x3 y3 | x6 y6 x7 y7
            const __m256 lo = _mm256_unpacklo_ps(x, y),
                         hi = _mm256_unpackhi_ps(x, y);
            float* o = dst + 2 * i;
            _mm256_storeu_ps(o, _mm256_permute2f128_ps(lo, hi, 0x20));
            _mm256_storeu_ps(o + 8, _mm256_permute2f128_ps(lo, hi, 0x31));
        }
        return i;
    }
    // Three components: output vector k holds values 8k..8k+7 of
    // x0 y0 z0 x1 ..., each the pixel of its index below, its component
    // chosen by the two blends (a set bit takes the second operand).
    const __m256i pixel0 = _mm256_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2),
                  pixel1 = _mm256_setr_epi32(2, 3, 3, 3, 4, 4, 4, 5),
                  pixel2 = _mm256_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7);
    for (; i + 8 <= n; i += 8) {
        const __m256 x = load8(src[0] + 2 * i, most),
                     y = load8(src[1] + 2 * i, most),
                     z = load8(src[2] + 2 * i, most);
        float* o = dst + 3 * i;
        _mm256_storeu_ps(o, pick3<0x92, 0x24>(x, y, z, pixel0));
        _mm256_storeu_ps(o + 8, pick3<0x24, 0x49>(x, y, z, pixel1));
        _mm256_storeu_ps(o + 16, pick3<0x49, 0x92>(x, y, z, pixel2));
    }
    return i;
}

// Eight halves as they are, NaN to +0.
COMICPASS_AVX2 inline __m128i load8_as_is(const unsigned char* src)
{
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src));
    const __m128i nan = _mm_cmpgt_epi16(
        _mm_and_si128(v, _mm_set1_epi16(0x7fff)), _mm_set1_epi16(0x7c00));
    return _mm_andnot_si128(nan, v);
}

// The byte shuffles that interleave three vectors of 8 halves: output
// vector k, byte b holds component c's byte at_[c][k][b] (0x80: none).
struct Interleave3 {
    alignas(16) uint8_t at_[3][3][16];
    constexpr Interleave3() : at_()
    {
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k)
                for (int b = 0; b < 16; ++b) {
                    const int value = 8 * k + b / 2; // in x0 y0 z0 x1 ...
                    at_[c][k][b] = value % 3 == c
                                       ? uint8_t(value / 3 * 2 + b % 2)
                                       : uint8_t(0x80);
                }
    }
};
constexpr Interleave3 interleave3;

// Returns how many pixels it did, a multiple of 8.
COMICPASS_AVX2 size_t halves_avx2(const unsigned char* const* src, int channels,
                                  Imath::half* dst, size_t n)
{
    size_t i = 0;
    auto* out = reinterpret_cast<unsigned char*>(dst);
    if (channels == 1) {
        for (; i + 8 <= n; i += 8)
            _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * i),
                             load8_as_is(src[0] + 2 * i));
        return i;
    }
    if (channels == 2) {
        for (; i + 8 <= n; i += 8) {
            const __m128i x = load8_as_is(src[0] + 2 * i),
                          y = load8_as_is(src[1] + 2 * i);
            auto* o = reinterpret_cast<__m128i*>(out + 4 * i);
            _mm_storeu_si128(o, _mm_unpacklo_epi16(x, y));
            _mm_storeu_si128(o + 1, _mm_unpackhi_epi16(x, y));
        }
        return i;
    }
    const auto mask = [](int c, int k) {
        return _mm_load_si128(
            reinterpret_cast<const __m128i*>(interleave3.at_[c][k]));
    };
    const __m128i masks[3][3] = {{mask(0, 0), mask(0, 1), mask(0, 2)},
                                 {mask(1, 0), mask(1, 1), mask(1, 2)},
                                 {mask(2, 0), mask(2, 1), mask(2, 2)}};
    for (; i + 8 <= n; i += 8) {
        const __m128i x = load8_as_is(src[0] + 2 * i),
                      y = load8_as_is(src[1] + 2 * i),
                      z = load8_as_is(src[2] + 2 * i);
        auto* o = reinterpret_cast<__m128i*>(out + 6 * i);
        for (int k = 0; k < 3; ++k)
            _mm_storeu_si128(
                o + k,
                _mm_or_si128(_mm_or_si128(_mm_shuffle_epi8(x, masks[0][k]),
                                          _mm_shuffle_epi8(y, masks[1][k])),
                             _mm_shuffle_epi8(z, masks[2][k])));
    }
    return i;
}

// Returns how many pixels it did, a multiple of 8. Multiplies and adds in
// luminance()'s order, and no FMA (not in the target): the same floats.
COMICPASS_AVX2 size_t luminance_avx2(const unsigned char* const* src,
                                     float* dst, size_t n)
{
    const __m256 most = _mm256_set1_ps(data_limit);
    const __m256 kr = _mm256_set1_ps(0.2126f), kg = _mm256_set1_ps(0.7152f),
                 kb = _mm256_set1_ps(0.0722f);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 r = load8(src[0] + 2 * i, most),
                     g = load8(src[1] + 2 * i, most),
                     b = load8(src[2] + 2 * i, most);
        _mm256_storeu_ps(dst + i,
                         _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(kr, r),
                                                     _mm256_mul_ps(kg, g)),
                                       _mm256_mul_ps(kb, b)));
    }
    return i;
}

COMICPASS_AVX2 size_t store_halves_avx2(const float* src, Imath::half* dst,
                                        size_t n)
{
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
        _mm_storeu_si128(
            reinterpret_cast<__m128i*>(dst + i),
            _mm256_cvtps_ph(_mm256_loadu_ps(src + i),
                            _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
    return i;
}
#endif

} // namespace

namespace {

// decode_run() of half (T = Imath::half) or float samples, eight at a time
// first where the CPU has AVX2 and the samples are consecutive.
template <class T>
void decode_samples(const unsigned char* src, size_t pixel_bytes, float* dst,
                    size_t stride, size_t n, bool id)
{
    size_t done = 0;
#if COMICPASS_X86
    if (avx2_f16c && pixel_bytes == sizeof(T))
        done = channel_strided<std::is_same_v<T, Imath::half>>(
            src, dst, stride, n, id ? id_limit : data_limit);
#endif
    decode_run<T>(src + done * pixel_bytes, pixel_bytes, dst + done * stride,
                  stride, n - done, id);
}

} // namespace

void decode_channel(const unsigned char* src, SampleType format,
                    size_t pixel_bytes, float* dst, size_t stride, size_t n,
                    bool id)
{
    switch (format) {
    case SampleType::Half:
        decode_samples<Imath::half>(src, pixel_bytes, dst, stride, n, id);
        break;
    case SampleType::Float:
        decode_samples<float>(src, pixel_bytes, dst, stride, n, id);
        break;
    case SampleType::Uint:
        decode_run<uint32_t>(src, pixel_bytes, dst, stride, n, id);
        break;
    }
}

void halves_to_floats(const unsigned char* const* src, size_t src_stride,
                      int channels, float* dst, size_t n, bool id)
{
    const float limit = id ? id_limit : data_limit;
    size_t i = 0;
#if COMICPASS_X86
    if (avx2_f16c && src_stride == 2)
        i = floats_avx2(src, channels, dst, n, limit);
#endif
    for (; i < n; ++i)
        for (int c = 0; c < channels; ++c)
            dst[i * size_t(channels) + size_t(c)] =
                decode_half(src[c] + i * src_stride, limit);
}

void halves_to_halves(const unsigned char* const* src, size_t src_stride,
                      int channels, Imath::half* dst, size_t n)
{
    size_t i = 0;
#if COMICPASS_X86
    if (avx2_f16c && src_stride == 2)
        i = halves_avx2(src, channels, dst, n);
#endif
    for (; i < n; ++i)
        for (int c = 0; c < channels; ++c)
            dst[i * size_t(channels) + size_t(c)].setBits(
                half_bits_as_is(src[c] + i * src_stride));
}

void halves_to_luminance(const unsigned char* const* src, size_t src_stride,
                         float* dst, size_t n)
{
    size_t i = 0;
#if COMICPASS_X86
    if (avx2_f16c && src_stride == 2)
        i = luminance_avx2(src, dst, n);
#endif
    for (; i < n; ++i)
        dst[i] = luminance(decode_half(src[0] + i * src_stride, data_limit),
                           decode_half(src[1] + i * src_stride, data_limit),
                           decode_half(src[2] + i * src_stride, data_limit));
}

void store_halves(const float* src, Imath::half* dst, size_t n)
{
    size_t i = 0;
#if COMICPASS_X86
    if (avx2_f16c)
        i = store_halves_avx2(src, dst, n);
#endif
    for (; i < n; ++i)
        dst[i] = Imath::half(src[i]);
}

} // namespace comicpass::unpack
