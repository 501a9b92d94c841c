// comicpass: what the CPU can run, for the vector kernels that have a
// wider version (internal).
#pragma once

namespace comicpass {

/// AVX2 and F16C, with the OS saving their registers: found once.
bool cpu_has_avx2_f16c();

} // namespace comicpass
