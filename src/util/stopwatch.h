// comicpass: wall-clock intervals for -v timings (internal).
#pragma once

#include <chrono>

namespace comicpass {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t)
{
    return std::chrono::duration<double>(Clock::now() - t).count();
}

} // namespace comicpass
