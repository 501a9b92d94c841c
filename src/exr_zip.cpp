// comicpass: OpenEXR's ZIP and ZIPS chunks undone in one pass.
//
// OpenEXR 3.1 undoes its ZIP filter a byte at a time: a running sum (each
// byte depends on the one before), then a second pass interleaving the two
// halves. On a 1080p G-buffer that is as much CPU time as inflating. The
// running sum is a prefix sum mod 256, which SSE2 does 16 bytes at a time
// in four shifted adds; the second half's sum starts from the first half's
// total (a SAD pass, at memory speed), so both halves run side by side and
// are interleaved as they are summed.
#include "exr_zip.h"

#include <libdeflate.h>

#if defined(__SSE2__) && defined(__x86_64__)
#define COMICPASS_SSE2 1
#include <emmintrin.h>
#else
#define COMICPASS_SSE2 0
#endif

namespace comicpass {

namespace {

/// The byte sum of d[0..n) minus 128 for each byte after the first, mod 256:
/// the value of the running sum's last byte.
uint8_t running_sum_end(const uint8_t* d, size_t n)
{
    uint64_t total = 0;
    size_t i = 0;
#if COMICPASS_SSE2
    const __m128i zero = _mm_setzero_si128();
    __m128i acc = zero;
    for (; i + 16 <= n; i += 16)
        acc = _mm_add_epi64(
            acc, _mm_sad_epu8(
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(d + i)),
                     zero));
    total = uint64_t(_mm_cvtsi128_si64(acc)) +
            uint64_t(_mm_cvtsi128_si64(_mm_unpackhi_epi64(acc, acc)));
#endif
    for (; i < n; ++i)
        total += d[i];
    // Every byte but the first carries the +128 bias.
    return uint8_t(total - (n > 0 ? 128u * (n - 1) : 0u));
}

#if COMICPASS_SSE2
/// The running sum of 16 biased differences, continuing from `carry` (the
/// sum before them, broadcast to every byte).
inline __m128i running_sum16(__m128i v, __m128i carry)
{
    v = _mm_sub_epi8(v, _mm_set1_epi8(char(0x80)));
    v = _mm_add_epi8(v, _mm_slli_si128(v, 1));
    v = _mm_add_epi8(v, _mm_slli_si128(v, 2));
    v = _mm_add_epi8(v, _mm_slli_si128(v, 4));
    v = _mm_add_epi8(v, _mm_slli_si128(v, 8));
    return _mm_add_epi8(v, carry);
}

inline __m128i broadcast_last(__m128i v)
{
    // Byte 15 to every byte.
    v = _mm_unpackhi_epi8(v, v);    // bytes 8..15 doubled
    v = _mm_unpackhi_epi16(v, v);   // 12..15
    v = _mm_shuffle_epi32(v, 0xff); // 15
    return v;
}
#endif

} // namespace

void undo_exr_zip_filter(const uint8_t* d, size_t size, uint8_t* out)
{
    if (size == 0)
        return;
    const size_t half = (size + 1) / 2; // the even bytes
    const size_t odd = size - half;
    const uint8_t* a = d;        // differences of out[0], out[2], ...
    const uint8_t* b = d + half; // out[1], out[3], ...
    // The first byte has no bias; the sum before the odd bytes is the
    // whole first half's.
    uint8_t sa = uint8_t(a[0]);
    uint8_t sb = running_sum_end(a, half);
    out[0] = sa;
    size_t i = 1; // index into both halves: out[2i] = A[i], out[2i+1] = B[i]
    if (odd > 0) {
        sb = uint8_t(sb + b[0] - 128);
        out[1] = sb;
    }
    // b[0] is done; B's running sum for index i uses b[i].
#if COMICPASS_SSE2
    __m128i carry_a = _mm_set1_epi8(char(sa)),
            carry_b = _mm_set1_epi8(char(sb));
    for (; i + 16 <= odd; i += 16) {
        const __m128i va = running_sum16(
            _mm_loadu_si128(reinterpret_cast<const __m128i*>(a + i)), carry_a);
        const __m128i vb = running_sum16(
            _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + i)), carry_b);
        carry_a = broadcast_last(va);
        carry_b = broadcast_last(vb);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * i),
                         _mm_unpacklo_epi8(va, vb));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * i + 16),
                         _mm_unpackhi_epi8(va, vb));
    }
    sa = uint8_t(_mm_cvtsi128_si32(carry_a));
    sb = uint8_t(_mm_cvtsi128_si32(carry_b));
#endif
    for (; i < odd; ++i) {
        sa = uint8_t(sa + a[i] - 128);
        sb = uint8_t(sb + b[i] - 128);
        out[2 * i] = sa;
        out[2 * i + 1] = sb;
    }
    for (; i < half; ++i) { // an odd size: one even byte more
        sa = uint8_t(sa + a[i] - 128);
        out[2 * i] = sa;
    }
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

} // namespace comicpass
