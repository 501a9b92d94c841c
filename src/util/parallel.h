// comicpass: the parallel loops of the decoder, the colour transforms and
// the pass scheduler, on oneTBB's shared worker pool.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

namespace comicpass {

/// The most threads one loop uses when it is not told: the process limit
/// set by set_thread_limit(), else $OPENIMAGEIO_THREADS, else the
/// machine's hardware threads.
int thread_limit();

/// Cap the threads of every loop of the process (and OpenEXR's own pool,
/// which its C++ writer compresses with); 0 leaves it as it is.
void set_thread_limit(int threads);

/// OpenEXR's pool, which its C++ writer compresses with, sized to
/// `threads` (0: thread_limit()) unless something sized it already
/// (set_thread_limit(), an earlier call): it is off until sized, and the
/// writer then compresses every chunk on the thread that writes. Safe
/// from any thread.
void size_exr_pool(int threads);

/// A render's pools started: OpenEXR's (size_exr_pool()); and
/// oneTBB's workers, on a thread of this object's, beside what the caller
/// does next (reading the config, opening the file), where a run's first
/// loop would otherwise wait for oneTBB to set itself up and start its
/// threads. The destructor waits for that thread.
class ThreadPoolStart {
public:
    ThreadPoolStart();
    ~ThreadPoolStart();
    ThreadPoolStart(const ThreadPoolStart&) = delete;
    ThreadPoolStart& operator=(const ThreadPoolStart&) = delete;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// fn(i) for every i in [begin, end), each index a task of its own, on up
/// to `threads` threads (0: thread_limit()). The calling thread takes
/// part; an exception thrown by fn is rethrown here.
void parallel_for(int64_t begin, int64_t end,
                  const std::function<void(int64_t)>& fn, int threads = 0);

/// fn() started on the thread pool (the run's `threads`, 0: thread_limit())
/// while the caller goes on with other work there, such as decoding the
/// next strip while the passes paint this one; wait() takes part in it
/// until it is done and rethrows what it threw. With one thread, fn runs
/// at once, in the constructor.
class BackgroundTask {
public:
    BackgroundTask(const std::function<void()>& fn, int threads = 0);
    ~BackgroundTask();
    BackgroundTask(const BackgroundTask&) = delete;
    BackgroundTask& operator=(const BackgroundTask&) = delete;
    void wait();

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

} // namespace comicpass
