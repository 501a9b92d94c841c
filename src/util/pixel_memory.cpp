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

// Planes and scratch buffers from 16 KB to 8 MB (a strip's planes, a small
// frame's, the passes' scratch) carved one after another from chunks of
// huge pages, and kept by size when freed for the next frame's request of
// the size: each would otherwise be a fresh mapping of 4 KB pages, faulted
// in one by one on every frame, or, rounded up to whole huge pages, hold
// memory it never uses (docs/PERFORMANCE.md). Chunks are never handed
// back; past a bound, blocks come from allocate_pixel_memory.
class BlockPool {
public:
    static constexpr size_t min_bytes = size_t(16) << 10;
    /// Larger blocks take huge pages of their own.
    static constexpr size_t max_bytes = size_t(8) << 20;

    void* take(size_t bytes)
    {
        const size_t rounded = (bytes + granule - 1) / granule * granule;
        std::lock_guard<std::mutex> lock(m_mutex);
        std::vector<void*>& free = m_free[rounded];
        void* block = nullptr;
        if (!free.empty()) {
            block = free.back();
            free.pop_back();
        } else {
            if (m_chunks.empty() || m_chunk_used + rounded > chunk_bytes) {
                if ((m_chunks.size() + 1) * chunk_bytes > max_pool_bytes)
                    return nullptr;
                void* chunk = std::aligned_alloc(huge_page_bytes, chunk_bytes);
                if (!chunk)
                    return nullptr;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
                madvise(chunk, chunk_bytes, MADV_HUGEPAGE);
#endif
                m_chunks.push_back(static_cast<unsigned char*>(chunk));
                m_chunk_used = 0;
            }
            block = m_chunks.back() + m_chunk_used;
            m_chunk_used += rounded;
        }
        m_live.emplace(block, rounded);
        return block;
    }
    /// Keeps `block` for its size's next request if it is one of ours;
    /// false when the caller should free it.
    bool give_back(void* block)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        const auto it = m_live.find(block);
        if (it == m_live.end())
            return false;
        m_free[it->second].push_back(block);
        m_live.erase(it);
        return true;
    }

private:
    static constexpr size_t granule = size_t(16) << 10;
    static constexpr size_t chunk_bytes = 2 * max_bytes;
    static constexpr size_t max_pool_bytes = size_t(512) << 20;
    std::mutex m_mutex;
    std::vector<unsigned char*> m_chunks; ///< the last is being carved
    size_t m_chunk_used = 0;
    std::unordered_map<void*, size_t> m_live;
    std::unordered_map<size_t, std::vector<void*>> m_free;
};

BlockPool& block_pool()
{
    static BlockPool* pool = new BlockPool; // never destroyed, as the cache
    return *pool;
}

// Under AddressSanitizer, blocks carved from one chunk would hide overruns
// from it: plane memory is allocate_pixel_memory's there.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool pack_plane_memory = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool pack_plane_memory = false;
#else
constexpr bool pack_plane_memory = true;
#endif
#else
constexpr bool pack_plane_memory = true;
#endif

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

bool plane_memory_is_packed() { return pack_plane_memory; }

void* allocate_pooled_memory(size_t bytes) noexcept
{
    PixelArena* const arena = std::exchange(current_arena, nullptr);
    void* memory = nullptr;
    try {
        memory = allocate_plane_memory(bytes);
    } catch (const std::bad_alloc&) {
    }
    current_arena = arena;
    return memory;
}

void* allocate_plane_memory(size_t bytes)
{
    if (current_arena)
        if (void* memory = current_arena->take(bytes))
            return memory;
    if (pack_plane_memory && bytes >= BlockPool::min_bytes &&
        bytes < BlockPool::max_bytes)
        if (void* block = block_pool().take(bytes))
            return block;
    return allocate_pixel_memory(bytes);
}

void free_pixel_memory(void* memory) noexcept
{
    // An arena's first plane has the address of the arena's own block,
    // which the cache knows: the arena is asked first.
    if (!memory || in_an_arena(memory) || block_cache().give_back(memory) ||
        (pack_plane_memory && block_pool().give_back(memory)))
        return;
    std::free(memory);
}

void release_pixel_memory(void* begin, void* end, size_t block_bytes) noexcept
{
#if defined(__linux__)
    // Whole huge pages only: a part of one splits it into small pages. A
    // block smaller than that (a small frame's plane, pooled) is kept.
    if (block_bytes < huge_page_threshold)
        return;
    const uintptr_t page = huge_page_bytes;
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
