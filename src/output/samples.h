// comicpass: output samples: every one finite, as a compositor downstream
// must never meet NaN or Inf (internal).
#pragma once

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <Imath/half.h>

#include <comicpass/options.h>

namespace comicpass {

template <class T> inline void put(unsigned char* dst, T value)
{
    std::memcpy(dst, &value, sizeof(T));
}

// Every output sample is finite: a compositor downstream must never meet
// NaN or Inf. NaN becomes 0 and the rest is clamped to the type's range
// (beyond 65504 a half is Inf).
inline float finite_in(float v, float max)
{
    return std::isnan(v) ? 0.0f : std::clamp(v, -max, max);
}

inline void put_sample(unsigned char* dst, SampleType type, float v)
{
    if (type == SampleType::Half)
        put(dst, Imath::half(finite_in(v, HALF_MAX)));
    else
        put(dst, finite_in(v, FLT_MAX));
}

// A display sample: 0..1 to 8 or 16 bits.
inline void put_display(unsigned char* dst, int bits, float v)
{
    const float unit = std::max(finite_in(v, 1.0f), 0.0f);
    if (bits == 16)
        put(dst, uint16_t(std::lround(unit * 65535.0f)));
    else
        put(dst, uint8_t(std::lround(unit * 255.0f)));
}

/// Copy one kept input sample, made finite as put_sample() makes them;
/// finite values, and IDs, stay bit for bit.
inline void put_kept(unsigned char* dst, const unsigned char* src,
                     SampleType fmt)
{
    if (fmt == SampleType::Half) {
        Imath::half h;
        std::memcpy(&h, src, sizeof(h));
        if (!h.isFinite())
            h = Imath::half(finite_in(float(h), HALF_MAX));
        put(dst, h);
    } else if (fmt == SampleType::Float) {
        float f;
        std::memcpy(&f, src, sizeof(f));
        put(dst, std::isfinite(f) ? f : finite_in(f, FLT_MAX));
    } else {
        std::memcpy(dst, src, sample_bytes(fmt));
    }
}

} // namespace comicpass
