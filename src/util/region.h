// comicpass: a rectangle of pixels (a data or display window, or the rows
// a pass runs over), half-open as OpenImageIO's ROI: [xbegin, xend) x
// [ybegin, yend).
#pragma once

#include <algorithm>
#include <cstddef>

namespace comicpass {

struct Region {
    int xbegin = 0, xend = 0, ybegin = 0, yend = 0;

    constexpr Region() = default;
    constexpr Region(int x0, int x1, int y0, int y1)
        : xbegin(x0), xend(x1), ybegin(y0), yend(y1)
    {
    }
    constexpr int width() const { return xend - xbegin; }
    constexpr int height() const { return yend - ybegin; }
    constexpr size_t npixels() const
    {
        return width() > 0 && height() > 0 ? size_t(width()) * size_t(height())
                                           : 0;
    }
    /// The smallest region holding both (an empty one adds nothing).
    constexpr Region bounding(const Region& other) const
    {
        if (npixels() == 0)
            return other;
        if (other.npixels() == 0)
            return *this;
        return {std::min(xbegin, other.xbegin), std::max(xend, other.xend),
                std::min(ybegin, other.ybegin), std::max(yend, other.yend)};
    }
    friend constexpr bool operator==(const Region& a, const Region& b)
    {
        return a.xbegin == b.xbegin && a.xend == b.xend &&
               a.ybegin == b.ybegin && a.yend == b.yend;
    }
    friend constexpr bool operator!=(const Region& a, const Region& b)
    {
        return !(a == b);
    }
};

} // namespace comicpass
