// comicpass: neighbourhood kernels.
#include "passes/common/taps.h"

#include <algorithm>
#include <cmath>

namespace comicpass {

std::vector<Tap> make_taps(KernelShape shape, float radius, float margin)
{
    std::vector<Tap> taps;
    const float reach = std::max(0.0f, radius + margin);
    const int r = int(std::ceil(reach));
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
            if (dx == 0 && dy == 0)
                continue;
            // Each shape measures distance in its own norm, so a square
            // kernel's antialiasing fringe is square too.
            float d = shape == KernelShape::Square
                          ? float(std::max(std::abs(dx), std::abs(dy)))
                          : std::sqrt(float(dx * dx + dy * dy));
            if (d <= reach)
                taps.push_back({dx, dy, d});
        }
    std::sort(taps.begin(), taps.end(), [](const Tap& a, const Tap& b) {
        if (a.distance != b.distance)
            return a.distance < b.distance;
        return a.dy != b.dy ? a.dy < b.dy : a.dx < b.dx;
    });
    return taps;
}

} // namespace comicpass
