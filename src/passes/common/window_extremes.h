// comicpass: sliding-window extremes over rows of lanes (internal), for
// bounds over a kernel's window at three operations an element whatever
// its size.
#pragma once

#include <algorithm>
#include <cstddef>

#include "util/pixel_memory.h"

namespace comicpass {

/// out[i] = op(in[i], ..., in[i + k - 1]) for i in [0, n - k], where each
/// element is `width` floats, reduced lane by lane: van Herk and
/// Gil-Werman's running extremes within blocks of k, so three operations
/// an element whatever the window's size.
template <class Op>
void window_reduce(const float* in, size_t n, size_t k, size_t width,
                   float* out, ScratchVector<float>& prefix,
                   ScratchVector<float>& suffix, Op op)
{
    prefix.resize(n * width);
    suffix.resize(n * width);
    for (size_t b = 0; b < n; b += k) {
        const size_t e = std::min(n, b + k);
        std::copy_n(in + b * width, width, prefix.data() + b * width);
        for (size_t i = b + 1; i < e; ++i) {
            const float* a = in + i * width;
            float* g = prefix.data() + i * width;
            const float* before = g - width;
            for (size_t w = 0; w < width; ++w)
                g[w] = op(before[w], a[w]);
        }
        std::copy_n(in + (e - 1) * width, width,
                    suffix.data() + (e - 1) * width);
        for (size_t i = e - 1; i-- > b;) {
            const float* a = in + i * width;
            float* h = suffix.data() + i * width;
            const float* after = h + width;
            for (size_t w = 0; w < width; ++w)
                h[w] = op(after[w], a[w]);
        }
    }
    for (size_t i = 0; i + k <= n; ++i) {
        const float* h = suffix.data() + i * width;
        const float* g = prefix.data() + (i + k - 1) * width;
        float* o = out + i * width;
        for (size_t w = 0; w < width; ++w)
            o[w] = op(h[w], g[w]);
    }
}

} // namespace comicpass
