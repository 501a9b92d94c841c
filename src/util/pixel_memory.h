// comicpass: memory for pixel planes and decode buffers, and the vectors
// that hold them (internal).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <Imath/half.h>

namespace comicpass {

/// Memory for decode buffers and large planes. Buffers of 1 MB and more
/// are rounded up to whole transparent huge pages, where the system offers
/// them: first touching a frame's planes otherwise faults in every 4 KB
/// page, a large share of a run on a virtual machine (docs/PERFORMANCE.md).
/// A freed one is kept for the next request of as many huge pages.
/// Uninitialised; freed by free_pixel_memory whatever its size.
void* allocate_pixel_memory(size_t bytes);
/// Memory for a plane or a pass's scratch buffer, allocated once a frame:
/// from the PixelArena in use, else, from 16 KB to 8 MB, packed one after
/// another into shared huge pages (not each rounded up to whole ones) and
/// kept for the next request of its size once freed, else as
/// allocate_pixel_memory.
void* allocate_plane_memory(size_t bytes);
/// allocate_plane_memory() never from an arena, for memory that outlives
/// a frame (a thread's compressor); nullptr where none is left.
void* allocate_pooled_memory(size_t bytes) noexcept;
/// Whether allocate_plane_memory packs blocks (not under AddressSanitizer,
/// where blocks of one chunk would hide overruns from it).
bool plane_memory_is_packed();
/// Frees memory from either.
void free_pixel_memory(void* memory) noexcept;
/// The memory of [begin, end), inside a block of `block_bytes` from
/// allocate_pixel_memory, whose contents are no longer read, handed back
/// to the system while the block stays allocated: the pages wholly inside
/// it, in a block of huge pages (a smaller block keeps its memory: those
/// are pooled, and their huge pages would be split). Read again, what was
/// handed back holds zeros.
void release_pixel_memory(void* begin, void* end, size_t block_bytes) noexcept;

/// Memory for many planes that live and die together (a frame's survey
/// bands): one block of huge pages, handed out in order, so small planes
/// do not each fault in their 4 KB pages (docs/PERFORMANCE.md). While a
/// PixelArena::Use lives, its thread's allocate_pixel_memory() takes from
/// the arena while it has room; freeing arena memory does nothing, the
/// arena goes as a whole, after everything taken from it.
class PixelArena {
public:
    explicit PixelArena(size_t bytes);
    ~PixelArena();
    PixelArena(const PixelArena&) = delete;
    PixelArena& operator=(const PixelArena&) = delete;

    class Use {
    public:
        explicit Use(PixelArena& arena);
        ~Use();
        Use(const Use&) = delete;
        Use& operator=(const Use&) = delete;

    private:
        PixelArena* m_previous;
    };

    /// `bytes` from the arena, or null when it has no room left.
    void* take(size_t bytes);
    /// The arena's bytes handed out so far, from its start.
    unsigned char* begin() const { return m_block; }
    size_t used() const { return m_used; }
    size_t size() const { return m_bytes; }

private:
    unsigned char* m_block = nullptr;
    size_t m_bytes = 0, m_used = 0;
};

/// An allocator of plane memory (allocate_plane_memory), for the
/// passes' buffers that are sized once a frame and then reused region to
/// region: their first touch then costs few page faults too. Elements are
/// value-initialised, as with std::allocator.
template <class T> struct ScratchAllocator : std::allocator<T> {
    template <class U> struct rebind {
        using other = ScratchAllocator<U>;
    };
    ScratchAllocator() = default;
    template <class U> ScratchAllocator(const ScratchAllocator<U>&) noexcept {}
    T* allocate(size_t n)
    {
        return static_cast<T*>(allocate_plane_memory(n * sizeof(T)));
    }
    void deallocate(T* p, size_t) noexcept { free_pixel_memory(p); }
};

/// An allocator of plane memory that leaves new elements uninitialised:
/// planes are always written by the decoder before anything reads them,
/// and zero-filling a full-frame plane first costs a pass over its memory
/// for nothing.
template <class T> struct UninitialisedAllocator : std::allocator<T> {
    template <class U> struct rebind {
        using other = UninitialisedAllocator<U>;
    };
    UninitialisedAllocator() = default;
    template <class U>
    UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept
    {
    }
    T* allocate(size_t n)
    {
        return static_cast<T*>(allocate_plane_memory(n * sizeof(T)));
    }
    void deallocate(T* p, size_t) noexcept { free_pixel_memory(p); }
    template <class U> void construct(U* p) noexcept
    {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args> void construct(U* p, Args&&... args)
    {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

using PixelVector = std::vector<float, UninitialisedAllocator<float>>;
using HalfVector =
    std::vector<Imath::half, UninitialisedAllocator<Imath::half>>;
/// A scratch buffer of pixel memory, value-initialised.
template <class T> using ScratchVector = std::vector<T, ScratchAllocator<T>>;

} // namespace comicpass
