// comicpass: what memory costs the first time it is written, against
// writing it again: 4 KB pages, transparent huge pages, and huge pages
// faulted in at once (MADV_POPULATE_WRITE), medians of ROUNDS blocks.
//   comicpass_first_touch [MB] [ROUNDS]
#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

double now()
{
    return std::chrono::duration<double>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

} // namespace

int main(int argc, char** argv)
{
    const size_t mb = argc > 1 ? size_t(std::atoi(argv[1])) : 32;
    const int rounds = argc > 2 ? std::atoi(argv[2]) : 5;
    const size_t bytes = mb << 20, huge = size_t(2) << 20;
    constexpr int populate_write = 23; // MADV_POPULATE_WRITE, Linux 5.14
    const struct {
        const char* name;
        int advice;
        bool populate;
    } kinds[] = {{"4 KB pages", MADV_NOHUGEPAGE, false},
                 {"huge pages", MADV_HUGEPAGE, false},
                 {"huge pages, populated", MADV_HUGEPAGE, true}};
    for (const auto& kind : kinds) {
        std::vector<double> first, again;
        for (int r = 0; r < rounds; ++r) {
            void* p = std::aligned_alloc(huge, bytes);
            if (!p)
                return 1;
            madvise(p, bytes, kind.advice);
            const double t0 = now();
            if (kind.populate)
                madvise(p, bytes, populate_write);
            std::memset(p, r + 1, bytes);
            const double t1 = now();
            std::memset(p, r + 2, bytes);
            const double t2 = now();
            first.push_back((t1 - t0) * 1e3 / double(mb));
            again.push_back((t2 - t1) * 1e3 / double(mb));
            std::free(p);
        }
        std::printf("%-22s first write %.3f ms/MB, again %.3f ms/MB\n",
                    kind.name, median(first), median(again));
    }
}
