// comicpass tests: the thread pools the loops run on.
#include <atomic>

#include <OpenEXR/ImfThreading.h>
#include <gtest/gtest.h>

#include "util/parallel.h"

using namespace comicpass;

namespace {

// OpenEXR's pool size for the test's life, put back after it.
class ExrPoolSize {
public:
    explicit ExrPoolSize(int threads) : m_saved(Imf::globalThreadCount())
    {
        Imf::setGlobalThreadCount(threads);
    }
    ~ExrPoolSize() { Imf::setGlobalThreadCount(m_saved); }

private:
    int m_saved;
};

int64_t sum_in_parallel(int64_t n)
{
    std::atomic<int64_t> sum{0};
    parallel_for(0, n, [&](int64_t i) { sum += i; });
    return sum.load();
}

} // namespace

TEST(ThreadPoolStart, SizesOpenExrsPoolWhereNothingHadAndLoopsRunOn)
{
    if (thread_limit() < 2)
        GTEST_SKIP() << "one hardware thread: nothing to start";
    const ExrPoolSize off(0);
    {
        const ThreadPoolStart start;
        // The loop runs beside the workers' start, and after it.
        EXPECT_EQ(sum_in_parallel(10000), 10000 * 9999 / 2);
        EXPECT_EQ(Imf::globalThreadCount(), thread_limit());
    }
    EXPECT_EQ(sum_in_parallel(777), 777 * 776 / 2);
}

TEST(ThreadPoolStart, KeepsAPoolSizeAlreadySet)
{
    if (thread_limit() < 2)
        GTEST_SKIP() << "one hardware thread: nothing to start";
    const ExrPoolSize set(thread_limit() + 1);
    const ThreadPoolStart start;
    EXPECT_EQ(Imf::globalThreadCount(), thread_limit() + 1);
}
