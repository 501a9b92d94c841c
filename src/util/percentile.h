// comicpass: a percentile of samples, for the noise and scale estimates
// made from a survey of a frame (internal).
#pragma once

#include <algorithm>
#include <cstddef>

namespace comicpass {

/// The value below which `fraction` (0..1) of `values` (a vector of
/// floats) lie; reorders them. `values` must not be empty.
template <class Values> float percentile(Values& values, double fraction)
{
    const size_t k =
        std::min(values.size() - 1, size_t(double(values.size()) * fraction));
    std::nth_element(values.begin(), values.begin() + long(k), values.end());
    return values[k];
}

} // namespace comicpass
