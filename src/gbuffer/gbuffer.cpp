// comicpass: the in-memory G-buffer.
#include "gbuffer/gbuffer.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <map>
#include <mutex>
#include <new>
#include <unordered_map>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace comicpass {

namespace {
// Huge pages are 2 MB on x86-64. A buffer of half of one or more is
// rounded up to whole ones and kept for reuse: OpenEXR Core's compressed
// chunk buffers (1-2 MB for a wide G-buffer) are freed and allocated again
// whenever a chunk is larger than the last, and on a virtual machine every
// fresh 4 KB page costs a page fault (docs/PERFORMANCE.md).
constexpr size_t huge_page_bytes = size_t(2) << 20;
constexpr size_t huge_page_threshold = huge_page_bytes / 2;
} // namespace

namespace {

// Freed blocks of huge-page size, kept for the next frame of a sequence:
// a frame's planes are the same sizes as the last frame's, and a block
// handed back to the system is faulted in and zeroed by the kernel again
// page by page, a large share of a frame's CPU time on a virtual machine
// (docs/PERFORMANCE.md). Bounded, so a run never holds much more than its
// peak.
class BlockCache {
public:
    void* take(size_t bytes)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        // The most recently freed of the size (equal keys are kept in
        // insertion order): its pages are the likeliest still cached.
        auto it = m_free.upper_bound(bytes);
        if (it == m_free.begin() || std::prev(it)->first != bytes)
            return nullptr;
        --it;
        void* block = it->second;
        m_free.erase(it);
        m_free_bytes -= bytes;
        m_live.emplace(block, bytes);
        return block;
    }
    void track(void* block, size_t bytes)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_live.emplace(block, bytes);
    }
    /// Keeps `block` for reuse if it is one of ours and there is room;
    /// false when the caller should free it.
    bool give_back(void* block)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        const auto it = m_live.find(block);
        if (it == m_live.end())
            return false;
        const size_t bytes = it->second;
        m_live.erase(it);
        if (m_free_bytes + bytes > max_cached_bytes) {
            std::free(block);
            return true;
        }
        m_free.emplace(bytes, block);
        m_free_bytes += bytes;
        return true;
    }

private:
    static constexpr size_t max_cached_bytes = size_t(1) << 30;
    std::mutex m_mutex;
    std::unordered_map<void*, size_t> m_live;
    std::multimap<size_t, void*> m_free;
    size_t m_free_bytes = 0;
};

BlockCache& block_cache()
{
    // Never destroyed: blocks may be freed by static destructors after it.
    static BlockCache* cache = new BlockCache;
    return *cache;
}

} // namespace

void* allocate_pixel_memory(size_t bytes)
{
    if (bytes < huge_page_threshold) {
        void* memory = std::malloc(std::max<size_t>(bytes, 1));
        if (!memory)
            throw std::bad_alloc();
        return memory;
    }
    const size_t rounded =
        (bytes + huge_page_bytes - 1) / huge_page_bytes * huge_page_bytes;
    if (void* reused = block_cache().take(rounded))
        return reused;
    void* memory = std::aligned_alloc(huge_page_bytes, rounded);
    if (!memory)
        throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    // Advice only: where THP is off, this fails and 4 KB pages are used.
    madvise(memory, rounded, MADV_HUGEPAGE);
#endif
    block_cache().track(memory, rounded);
    return memory;
}

void free_pixel_memory(void* memory) noexcept
{
    if (memory && !block_cache().give_back(memory))
        std::free(memory);
}

GBuffer::GBuffer(const Region& data_window, const Region& display_window)
    : m_data_window(data_window), m_display_window(display_window),
      m_rows_begin(data_window.ybegin), m_rows_end(data_window.yend),
      m_capacity_rows(data_window.height())
{
}

GBuffer::GBuffer(const Region& data_window, const Region& display_window,
                 int capacity_rows)
    : m_data_window(data_window), m_display_window(display_window),
      m_rows_begin(data_window.ybegin), m_rows_end(data_window.ybegin),
      m_capacity_rows(std::clamp(capacity_rows, 0, data_window.height()))
{
}

RolePlane& GBuffer::allocate(Role role, int channels, bool zero_fill, bool half)
{
    RolePlane& p = m_planes[static_cast<int>(role)];
    p.channels = channels > 0 ? channels : role_channel_count(role);
    p.half = half;
    const size_t n =
        size_t(m_capacity_rows) * size_t(width()) * size_t(p.channels);
    p.pixels.clear();
    p.halves.clear();
    if (half)
        p.halves = zero_fill ? HalfVector(n, Imath::half(0.0f)) : HalfVector(n);
    else
        p.pixels = zero_fill ? PixelVector(n, 0.0f) : PixelVector(n);
    return p;
}

size_t GBuffer::add_extra(int channels)
{
    RolePlane p;
    p.channels = channels;
    p.pixels = PixelVector(size_t(m_capacity_rows) * size_t(width()) *
                           size_t(channels));
    m_extra.push_back(std::move(p));
    return m_extra.size() - 1;
}

int GBuffer::slide_rows(int begin, int end)
{
    begin = std::max(begin, m_rows_begin);
    end = std::clamp(end, begin,
                     std::min(m_data_window.yend, begin + m_capacity_rows));
    const int keep_begin = std::max(begin, m_rows_begin);
    const int keep_end = std::min(end, m_rows_end);
    const auto slide = [&](RolePlane& p) {
        const size_t row = size_t(width()) * size_t(p.channels) *
                           (p.half ? sizeof(Imath::half) : sizeof(float));
        unsigned char* data =
            p.half ? reinterpret_cast<unsigned char*>(p.halves.data())
                   : reinterpret_cast<unsigned char*>(p.pixels.data());
        std::memmove(data, data + size_t(keep_begin - m_rows_begin) * row,
                     size_t(keep_end - keep_begin) * row);
    };
    if (keep_end > keep_begin && keep_begin > m_rows_begin) {
        for (RolePlane& p : m_planes)
            if (!p.empty())
                slide(p);
        for (RolePlane& p : m_extra)
            slide(p);
    }
    m_rows_begin = begin;
    m_rows_end = end;
    return std::max(begin, keep_end);
}

} // namespace comicpass
