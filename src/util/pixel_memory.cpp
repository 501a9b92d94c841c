// comicpass: memory for pixel planes and decode buffers.
#include "util/pixel_memory.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <iterator>
#include <map>
#include <mutex>
#include <new>
#include <unordered_map>
#include <vector>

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

namespace {

// The arena allocations go to on this thread (PixelArena::Use).
thread_local PixelArena* current_arena = nullptr;

// Every live arena, for free_pixel_memory() to know its pointers.
struct Arenas {
    std::mutex mutex;
    std::vector<const PixelArena*> live;
};

Arenas& arenas()
{
    static Arenas* all = new Arenas; // never destroyed, as the cache
    return *all;
}

bool in_an_arena(const void* memory)
{
    Arenas& all = arenas();
    std::lock_guard<std::mutex> lock(all.mutex);
    const auto* p = static_cast<const unsigned char*>(memory);
    return std::any_of(
        all.live.begin(), all.live.end(), [&](const PixelArena* arena) {
            return p >= arena->begin() && p < arena->begin() + arena->size();
        });
}

} // namespace

PixelArena::PixelArena(size_t bytes)
    : m_block(static_cast<unsigned char*>(
          allocate_pixel_memory(std::max(bytes, huge_page_threshold)))),
      m_bytes(std::max(bytes, huge_page_threshold))
{
    Arenas& all = arenas();
    std::lock_guard<std::mutex> lock(all.mutex);
    all.live.push_back(this);
}

PixelArena::~PixelArena()
{
    {
        Arenas& all = arenas();
        std::lock_guard<std::mutex> lock(all.mutex);
        all.live.erase(std::find(all.live.begin(), all.live.end(), this));
    }
    free_pixel_memory(m_block);
}

void* PixelArena::take(size_t bytes)
{
    constexpr size_t line = 64; // each plane on its own cache lines
    const size_t start = (m_used + line - 1) / line * line;
    if (start + bytes > m_bytes)
        return nullptr;
    m_used = start + bytes;
    return m_block + start;
}

PixelArena::Use::Use(PixelArena& arena) : m_previous(current_arena)
{
    current_arena = &arena;
}

PixelArena::Use::~Use() { current_arena = m_previous; }

void* allocate_pixel_memory(size_t bytes)
{
    if (current_arena)
        if (void* memory = current_arena->take(bytes))
            return memory;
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
    // An arena's first plane has the address of the arena's own block,
    // which the cache knows: the arena is asked first.
    if (!memory || in_an_arena(memory) || block_cache().give_back(memory))
        return;
    std::free(memory);
}

void release_pixel_memory(void* begin, void* end, size_t block_bytes) noexcept
{
#if defined(__linux__)
    // Whole pages only, huge ones in a block of them: a part of one splits
    // it into small pages.
    const uintptr_t page =
        block_bytes < huge_page_threshold ? 4096 : huge_page_bytes;
    const uintptr_t first =
        (reinterpret_cast<uintptr_t>(begin) + page - 1) / page * page;
    const uintptr_t last = reinterpret_cast<uintptr_t>(end) / page * page;
    if (last > first)
        madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
#else
    (void)begin;
    (void)end;
    (void)block_bytes;
#endif
}

} // namespace comicpass
