// comicpass: neighbourhood kernels, precomputed once per frame.
#pragma once

#include <vector>

namespace comicpass {

enum class KernelShape { Square, Circle };

/// One neighbour offset and its distance from the centre, in the kernel's
/// own norm (Chebyshev for the square, Euclidean for the circle).
struct Tap {
    int dx, dy;
    float distance;
};

/// The taps of a kernel of `radius` pixels, excluding the centre, sorted by
/// distance (then by dy, dx, so the order is fixed). A square kernel at
/// integer radius r has (2r+1)^2 - 1 taps; a circle keeps those within
/// radius + `margin` (the antialiasing fringe).
std::vector<Tap> make_taps(KernelShape shape, float radius,
                           float margin = 0.0f);

} // namespace comicpass
