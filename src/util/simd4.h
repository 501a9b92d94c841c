// comicpass: four-lane helpers on OpenImageIO's vfloat4 (SSE2 on x86-64,
// NEON on ARM) for the passes' vector loops (internal).
#pragma once

#include <OpenImageIO/simd.h>

namespace comicpass {

using OIIO::simd::vbool4;
using OIIO::simd::vfloat4;

// std::max, std::clamp and the GLSL smoothstep lane by lane, with the same
// comparisons, so a NaN propagates (or not) exactly as in scalar code.
// SSE's max(x, y) is x > y ? x : y and min(x, y) is x < y ? x : y: with the
// operands in this order they are std::max and std::clamp in one
// instruction each, where a select costs three.
inline vfloat4 max4(const vfloat4& a, const vfloat4& b)
{
#if OIIO_SIMD_SSE
    return OIIO::simd::max(b, a);
#else
    return OIIO::simd::select(a < b, b, a);
#endif
}

inline vfloat4 clamp4(const vfloat4& v, const vfloat4& lo, const vfloat4& hi)
{
#if OIIO_SIMD_SSE
    return OIIO::simd::min(hi, OIIO::simd::max(lo, v));
#else
    return OIIO::simd::select(v < lo, lo, OIIO::simd::select(hi < v, hi, v));
#endif
}

/// std::floor lane by lane. SSE2 has no rounding instruction and
/// OpenImageIO's floor() falls back to floorf() a lane: below 2^23 a float
/// is truncated through an integer and stepped down where it was
/// negative; from 2^23 up (and NaN, infinity) it is whole already. Only
/// the sign of a zero can differ (floor(-0) is +0 here).
inline vfloat4 floor4(const vfloat4& x)
{
#if OIIO_SIMD_SSE >= 4
    return _mm_floor_ps(x);
#elif OIIO_SIMD_SSE
    const vfloat4 t(_mm_cvtepi32_ps(_mm_cvttps_epi32(x)));
    const vfloat4 down = OIIO::simd::select(t > x, t - vfloat4::One(), t);
    return OIIO::simd::select(OIIO::simd::abs(x) < vfloat4(8388608.0f), down,
                              x);
#else
    return OIIO::simd::floor(x);
#endif
}

/// smoothstep(edge0, edge0 + span, x), with span = edge1 - edge0 computed
/// once by the caller (the same value, so the same result).
inline vfloat4 smoothstep4(const vfloat4& edge0, const vfloat4& span,
                           const vfloat4& x)
{
    const vfloat4 t =
        clamp4((x - edge0) / span, vfloat4::Zero(), vfloat4::One());
    return t * t * (vfloat4(3.0f) - vfloat4(2.0f) * t);
}

} // namespace comicpass
