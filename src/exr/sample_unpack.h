// comicpass: a chunk's samples into the G-buffer's planes: the reader's
// innermost loops, a vector at a time where the CPU allows.
#pragma once

#include <cstddef>

#include <Imath/half.h>

#include <comicpass/options.h>

namespace comicpass::unpack {

/// One channel of n native pixels, `pixel_bytes` apart, into floats
/// `stride` apart. Renderers write NaN and infinities, and passes must
/// never see them: NaN becomes 0 and an infinity +-1e30 (the background's
/// depth stays far, and finite). With `id` (object and material
/// identifiers) finite values keep their bits, for a Cryptomatte hash is
/// any finite float and two IDs that differ must stay different; only an
/// infinity is made finite, as +-FLT_MAX. Uint samples keep their value.
void decode_channel(const unsigned char* src, SampleType format,
                    size_t pixel_bytes, float* dst, size_t stride, size_t n,
                    bool id);

/// A role's `channels` (1 to 3) half channels, n values each, `src[c]`
/// the first of component c and the values `src_stride` bytes apart, into
/// n interleaved pixels: the floats decode_channel() gives, component by
/// component. Vector code where the values are consecutive (a decoded
/// line), scalar code otherwise.
void halves_to_floats(const unsigned char* const* src, size_t src_stride,
                      int channels, float* dst, size_t n, bool id);

/// The same into n interleaved pixels of halves: the bits as they are,
/// but NaN as +0, which is what decoding to a sanitized float and storing
/// that as half gives (a finite half round-trips exactly, and an infinity
/// clamped to +-1e30 rounds back to the infinity).
void halves_to_halves(const unsigned char* const* src, size_t src_stride,
                      int channels, Imath::half* dst, size_t n);

/// Three half channels (red, green, blue) as above into the luminance of
/// each pixel's decoded values, as comicpass::luminance() computes it.
void halves_to_luminance(const unsigned char* const* src, size_t src_stride,
                         float* dst, size_t n);

/// n floats to halves, rounding to nearest even as Imath does.
void store_halves(const float* src, Imath::half* dst, size_t n);

} // namespace comicpass::unpack
