// comicpass: OpenEXR's ZIP and ZIPS chunks undone in one pass.
//
// OpenEXR 3.1 undoes its ZIP filter a byte at a time: a running sum (each
// byte depends on the one before), then a second pass interleaving the two
// halves, as slow as inflating (docs/PERFORMANCE.md). The
// running sum is a prefix sum mod 256, which SIMD does a vector at a time
// in shifted adds; the second half's sum starts from the first half's
// total (a SAD pass, at memory speed), so both halves run side by side and
// are interleaved as they are summed. A reader that needs a few channels of
// each line takes their bytes and skips the rest (ZipUnfilter), summing the
// skipped differences without writing them. Where the CPU has AVX2 (cpuid)
// both go 32 bytes at a time, else 16 (SSE2), and the tails a byte at a
// time; each vector's prefix is summed apart from the carry, so the only
// chain from vector to vector is one add.
#include "exr/zip.h"

#include <algorithm>

#include <libdeflate.h>

#include "util/pixel_memory.h"

#if defined(__SSE2__) && defined(__x86_64__)
#define COMICPASS_SSE2 1
#include <immintrin.h>
#else
#define COMICPASS_SSE2 0
#endif

namespace comicpass {

namespace {

#if COMICPASS_SSE2
const bool cpu_has_avx2 = __builtin_cpu_supports("avx2");

/// The byte sum of d[0..n) 32 bytes at a time, two accumulators so the
/// adds do not wait for each other; returns how many bytes it summed.
__attribute__((target("avx2"))) size_t byte_sum_avx2(const uint8_t* d, size_t n,
                                                     uint64_t& total)
{
    const __m256i zero = _mm256_setzero_si256();
    __m256i acc0 = zero, acc1 = zero;
    size_t i = 0;
    for (; i + 64 <= n; i += 64) {
        acc0 = _mm256_add_epi64(
            acc0, _mm256_sad_epu8(_mm256_loadu_si256(
                                      reinterpret_cast<const __m256i*>(d + i)),
                                  zero));
        acc1 = _mm256_add_epi64(
            acc1,
            _mm256_sad_epu8(_mm256_loadu_si256(
                                reinterpret_cast<const __m256i*>(d + i + 32)),
                            zero));
    }
    const __m256i acc = _mm256_add_epi64(acc0, acc1);
    const __m128i sum = _mm_add_epi64(_mm256_castsi256_si128(acc),
                                      _mm256_extracti128_si256(acc, 1));
    total += uint64_t(_mm_cvtsi128_si64(sum)) +
             uint64_t(_mm_cvtsi128_si64(_mm_unpackhi_epi64(sum, sum)));
    return i;
}
#endif

/// The sum of d[0..n) less the bias 128 of each, mod 256: how far a
/// running sum moves over them.
uint8_t biased_sum(const uint8_t* d, size_t n)
{
    uint64_t total = 0;
    size_t i = 0;
#if COMICPASS_SSE2
    if (cpu_has_avx2)
        i = byte_sum_avx2(d, n, total);
    const __m128i zero = _mm_setzero_si128();
    __m128i acc = zero;
    for (; i + 16 <= n; i += 16)
        acc = _mm_add_epi64(
            acc, _mm_sad_epu8(
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(d + i)),
                     zero));
    total += uint64_t(_mm_cvtsi128_si64(acc)) +
             uint64_t(_mm_cvtsi128_si64(_mm_unpackhi_epi64(acc, acc)));
#endif
    for (; i < n; ++i)
        total += d[i];
    return uint8_t(total - 128u * n);
}

#if COMICPASS_SSE2
/// The running sum of 16 biased differences, from 0.
inline __m128i prefix16(__m128i v)
{
    v = _mm_sub_epi8(v, _mm_set1_epi8(char(0x80)));
    v = _mm_add_epi8(v, _mm_slli_si128(v, 1));
    v = _mm_add_epi8(v, _mm_slli_si128(v, 2));
    v = _mm_add_epi8(v, _mm_slli_si128(v, 4));
    return _mm_add_epi8(v, _mm_slli_si128(v, 8));
}

inline __m128i broadcast_last(__m128i v)
{
    // Byte 15 to every byte.
    v = _mm_unpackhi_epi8(v, v);    // bytes 8..15 doubled
    v = _mm_unpackhi_epi16(v, v);   // 12..15
    v = _mm_shuffle_epi32(v, 0xff); // 15
    return v;
}

/// take()'s pairs [i, end) 16 at a time: the even bytes' running sum
/// continues from `sa`, the odd bytes' from `sb`, interleaved into `o`.
/// Returns the first pair not done.
size_t take_pairs_sse2(const uint8_t* a, const uint8_t* b, size_t i, size_t end,
                       uint8_t*& o, uint8_t& sa, uint8_t& sb)
{
    __m128i carry_a = _mm_set1_epi8(char(sa)),
            carry_b = _mm_set1_epi8(char(sb));
    for (; i + 16 <= end; i += 16, o += 32) {
        const __m128i pa =
            prefix16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + i)));
        const __m128i pb =
            prefix16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(b + i)));
        const __m128i va = _mm_add_epi8(pa, carry_a),
                      vb = _mm_add_epi8(pb, carry_b);
        carry_a = _mm_add_epi8(carry_a, broadcast_last(pa));
        carry_b = _mm_add_epi8(carry_b, broadcast_last(pb));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(o),
                         _mm_unpacklo_epi8(va, vb));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(o + 16),
                         _mm_unpackhi_epi8(va, vb));
    }
    sa = uint8_t(_mm_cvtsi128_si32(carry_a));
    sb = uint8_t(_mm_cvtsi128_si32(carry_b));
    return i;
}

/// The running sum of 32 biased differences, from 0: each 16-byte lane's,
/// then the low lane's total added to the high lane.
__attribute__((target("avx2"))) inline __m256i prefix32(__m256i v)
{
    v = _mm256_sub_epi8(v, _mm256_set1_epi8(char(0x80)));
    v = _mm256_add_epi8(v, _mm256_slli_si256(v, 1));
    v = _mm256_add_epi8(v, _mm256_slli_si256(v, 2));
    v = _mm256_add_epi8(v, _mm256_slli_si256(v, 4));
    v = _mm256_add_epi8(v, _mm256_slli_si256(v, 8));
    const __m256i lane_totals = _mm256_shuffle_epi8(v, _mm256_set1_epi8(15));
    return _mm256_add_epi8(
        v, _mm256_permute2x128_si256(lane_totals, lane_totals, 0x08));
}

/// Byte 31 to every byte.
__attribute__((target("avx2"))) inline __m256i broadcast_last32(__m256i v)
{
    return _mm256_permute4x64_epi64(
        _mm256_shuffle_epi8(v, _mm256_set1_epi8(15)), 0xff);
}

/// take_pairs_sse2() 32 pairs at a time.
__attribute__((target("avx2"))) size_t
take_pairs_avx2(const uint8_t* a, const uint8_t* b, size_t i, size_t end,
                uint8_t*& o, uint8_t& sa, uint8_t& sb)
{
    __m256i carry_a = _mm256_set1_epi8(char(sa)),
            carry_b = _mm256_set1_epi8(char(sb));
    for (; i + 32 <= end; i += 32, o += 64) {
        const __m256i pa = prefix32(
            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + i)));
        const __m256i pb = prefix32(
            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + i)));
        const __m256i va = _mm256_add_epi8(pa, carry_a),
                      vb = _mm256_add_epi8(pb, carry_b);
        carry_a = _mm256_add_epi8(carry_a, broadcast_last32(pa));
        carry_b = _mm256_add_epi8(carry_b, broadcast_last32(pb));
        // unpack interleaves within lanes: pairs 0-7 | 16-23 and 8-15 |
        // 24-31, put back in order across the lanes.
        const __m256i lo = _mm256_unpacklo_epi8(va, vb),
                      hi = _mm256_unpackhi_epi8(va, vb);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(o),
                            _mm256_permute2x128_si256(lo, hi, 0x20));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + 32),
                            _mm256_permute2x128_si256(lo, hi, 0x31));
    }
    sa = uint8_t(_mm_cvtsi128_si32(_mm256_castsi256_si128(carry_a)));
    sb = uint8_t(_mm_cvtsi128_si32(_mm256_castsi256_si128(carry_b)));
    return i;
}
#endif

} // namespace

ZipUnfilter::ZipUnfilter(const uint8_t* inflated, size_t size)
    : m_a(inflated), m_b(inflated + (size + 1) / 2), m_half((size + 1) / 2),
      m_odd(size / 2)
{
    // out[2i] is sa after a[i], out[2i+1] sb after b[i], each byte adding
    // its difference less the bias 128. sa starts from 128, which leaves
    // the first byte as it is (it has no bias); sb from where sa ends.
    m_sa = 128;
    m_sb = uint8_t(128 + biased_sum(m_a, m_half));
}

void ZipUnfilter::take(size_t n, uint8_t* out)
{
    size_t i = m_i;
    const size_t pairs = std::min(n / 2, m_odd - std::min(m_odd, i));
    const size_t end = i + pairs;
    uint8_t sa = m_sa, sb = m_sb;
    uint8_t* o = out;
#if COMICPASS_SSE2
    if (cpu_has_avx2)
        i = take_pairs_avx2(m_a, m_b, i, end, o, sa, sb);
    i = take_pairs_sse2(m_a, m_b, i, end, o, sa, sb);
#endif
    for (; i < end; ++i, o += 2) {
        sa = uint8_t(sa + m_a[i] - 128);
        sb = uint8_t(sb + m_b[i] - 128);
        o[0] = sa;
        o[1] = sb;
    }
    // An odd-sized chunk ends with an even byte that has no odd one.
    if (n % 2 == 1 && i < m_half) {
        sa = uint8_t(sa + m_a[i] - 128);
        *o = sa;
        ++i;
    }
    m_i = i;
    m_sa = sa;
    m_sb = sb;
}

void ZipUnfilter::skip(size_t n)
{
    // Only the sums of the skipped differences: no bytes written.
    const size_t pairs = std::min(n / 2, m_odd - std::min(m_odd, m_i));
    m_sa = uint8_t(m_sa + biased_sum(m_a + m_i, pairs));
    m_sb = uint8_t(m_sb + biased_sum(m_b + m_i, pairs));
    m_i += pairs;
}

void undo_exr_zip_filter(const uint8_t* d, size_t size, uint8_t* out)
{
    if (size == 0)
        return;
    ZipUnfilter(d, size).take(size, out);
}

bool undo_exr_zip(libdeflate_decompressor* inflater, const uint8_t* packed,
                  size_t packed_size, uint8_t* scratch, uint8_t* out,
                  size_t out_size)
{
    size_t got = 0;
    if (libdeflate_zlib_decompress(inflater, packed, packed_size, scratch,
                                   out_size, &got) != LIBDEFLATE_SUCCESS ||
        got != out_size)
        return false;
    undo_exr_zip_filter(scratch, out_size, out);
    return true;
}

void give_libdeflate_pooled_memory()
{
    libdeflate_set_memory_allocator(allocate_pooled_memory, free_pixel_memory);
}

} // namespace comicpass
