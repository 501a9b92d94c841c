// comicpass: parallel loops on oneTBB.
#include "util/parallel.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <system_error>
#include <thread>

#include <OpenEXR/ImfThreading.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

namespace comicpass {

namespace {

std::atomic<int> configured_limit{0};

std::mutex& control_mutex()
{
    static std::mutex m;
    return m;
}

// One arena per thread count asked for, made on first use and kept: an
// arena is cheap to enter, not to build.
tbb::task_arena& arena_for(int threads)
{
    static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
    std::lock_guard<std::mutex> lock(control_mutex());
    std::unique_ptr<tbb::task_arena>& a = arenas[threads];
    if (!a)
        a = std::make_unique<tbb::task_arena>(threads);
    return *a;
}

} // namespace

int thread_limit()
{
    if (const int limit = configured_limit.load(); limit > 0)
        return limit;
    // Farm set-ups that cap OpenImageIO's pool for every tool cap this too.
    static const int from_environment = [] {
        const char* env = std::getenv("OPENIMAGEIO_THREADS");
        return env ? std::atoi(env) : 0;
    }();
    return from_environment > 0
               ? from_environment
               : std::max(1, int(std::thread::hardware_concurrency()));
}

void set_thread_limit(int threads)
{
    if (threads <= 0)
        return;
    static std::unique_ptr<tbb::global_control> control;
    {
        std::lock_guard<std::mutex> lock(control_mutex());
        control = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, size_t(threads));
    }
    configured_limit = threads;
    Imf::setGlobalThreadCount(threads);
}

void parallel_for(int64_t begin, int64_t end,
                  const std::function<void(int64_t)>& fn, int threads)
{
    if (end <= begin)
        return;
    const int n = int(
        std::min<int64_t>(threads > 0 ? threads : thread_limit(), end - begin));
    if (n <= 1) {
        for (int64_t i = begin; i < end; ++i)
            fn(i);
        return;
    }
    // Isolated: a thread waiting for the loop's last indices takes no other
    // work. Otherwise a worker running a BackgroundTask's loop could take
    // the wait() of that same task, which a thread that found the arena's
    // slots full handed to the arena, and wait on itself for ever.
    arena_for(n).execute([&] {
        tbb::this_task_arena::isolate([&] {
            tbb::parallel_for(
                tbb::blocked_range<int64_t>(begin, end, 1),
                [&](const tbb::blocked_range<int64_t>& r) {
                    for (int64_t i = r.begin(); i < r.end(); ++i)
                        fn(i);
                },
                tbb::simple_partitioner());
        });
    });
}

struct ThreadPoolStart::Impl {
    std::thread thread;
};

void size_exr_pool(int threads)
{
    const int n = threads > 0 ? threads : thread_limit();
    if (n <= 1)
        return;
    // Once, so renders on several threads at a time (Python's) do not
    // race to size it.
    static std::once_flag sized;
    std::call_once(sized, [n] {
        if (Imf::globalThreadCount() == 0)
            Imf::setGlobalThreadCount(n);
    });
}

ThreadPoolStart::ThreadPoolStart()
{
    const int n = thread_limit();
    if (n <= 1)
        return;
    size_exr_pool(n);
    m_impl = std::make_unique<Impl>();
    // A task for each thread asks oneTBB for every worker; they stay up
    // for the loops that follow. Without a thread to spare, the first loop
    // starts them, as it would have.
    try {
        m_impl->thread = std::thread([n] {
            try {
                const auto nothing = [](int64_t) {};
                parallel_for(0, n, nothing, n);
            } catch (...) {
            }
        });
    } catch (const std::system_error&) {
        m_impl.reset();
    }
}

ThreadPoolStart::~ThreadPoolStart()
{
    if (m_impl)
        m_impl->thread.join();
}

struct BackgroundTask::Impl {
    tbb::task_arena* arena = nullptr;
    tbb::task_group group;
    bool waited = false;
};

BackgroundTask::BackgroundTask(const std::function<void()>& fn, int threads)
{
    const int n = threads > 0 ? threads : thread_limit();
    if (n <= 1) {
        fn();
        return;
    }
    m_impl = std::make_unique<Impl>();
    m_impl->arena = &arena_for(n);
    m_impl->arena->execute([&] { m_impl->group.run(fn); });
}

void BackgroundTask::wait()
{
    if (!m_impl || m_impl->waited)
        return;
    m_impl->waited = true;
    m_impl->arena->execute([&] { m_impl->group.wait(); });
}

BackgroundTask::~BackgroundTask()
{
    // Unwinding from the caller's own failure: the task must end before
    // what it works on goes, and its own failure is not the news.
    try {
        wait();
    } catch (...) {
    }
}

} // namespace comicpass
