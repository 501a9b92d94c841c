// comicpass: what the CPU can run.
#include "util/cpu.h"

#if defined(__x86_64__)
#include <cpuid.h>
#endif

namespace comicpass {

namespace {

#if defined(__x86_64__)
// AVX2 and F16C, with the OS saving the YMM registers (cpuid leaves 1 and
// 7, and XCR0; clang 14's __builtin_cpu_supports knows no "f16c").
bool detect()
{
    unsigned a = 0, b = 0, c = 0, d = 0;
    if (!__get_cpuid(1, &a, &b, &c, &d))
        return false;
    const bool osxsave = c & (1u << 27), avx = c & (1u << 28),
               f16c = c & (1u << 29);
    if (!(osxsave && avx && f16c))
        return false;
    unsigned lo = 0, hi = 0;
    __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    if ((lo & 6u) != 6u) // XMM and YMM state
        return false;
    if (!__get_cpuid_count(7, 0, &a, &b, &c, &d))
        return false;
    return b & (1u << 5);
}

#else
bool detect() { return false; }
#endif

} // namespace

bool cpu_has_avx2_f16c()
{
    static const bool has = detect();
    return has;
}

} // namespace comicpass
