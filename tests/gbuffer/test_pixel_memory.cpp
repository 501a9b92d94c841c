// comicpass tests: the G-buffer's plane and chunk memory.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <comicpass/error.h>

#include "gbuffer/gbuffer_file.h"

#include "synthetic.h"

using namespace comicpass;
using namespace comicpass::testkit;

TEST(PixelMemory, FreedPlaneMemoryIsReusedForTheNextFrame)
{
    // A sequence's frames have planes of the same sizes: a freed block of
    // huge-page size comes back for the next request of its size (no new
    // pages to fault in), not for another size; small ones go to malloc.
    const size_t plane = size_t(1920) * 1080 * 3 * sizeof(float);
    void* first = allocate_pixel_memory(plane);
    std::memset(first, 0x5a, plane);
    free_pixel_memory(first);
    void* other = allocate_pixel_memory(plane * 2);
    EXPECT_NE(other, first);
    void* again = allocate_pixel_memory(plane);
    EXPECT_EQ(again, first);
    free_pixel_memory(again);
    free_pixel_memory(other);
    void* small = allocate_pixel_memory(1000);
    free_pixel_memory(small);
    free_pixel_memory(nullptr);
}

TEST(PixelMemory, ChunkBuffersOfSimilarSizesShareMemory)
{
    // OpenEXR Core frees a pipeline's compressed-chunk buffer and asks for
    // a new one whenever a chunk is larger than the last (1-2 MB for a
    // wide G-buffer): sizes within the same whole number of huge pages get
    // the freed block back, so its pages are not faulted in again.
    const size_t chunk = size_t(1300) << 10;
    void* first = allocate_pixel_memory(chunk);
    std::memset(first, 0x5a, chunk);
    free_pixel_memory(first);
    void* larger = allocate_pixel_memory(chunk + (size_t(500) << 10));
    EXPECT_EQ(larger, first);
    // The same pages, not a fresh mapping at the same address.
    EXPECT_EQ(static_cast<unsigned char*>(larger)[chunk - 1], 0x5a);
    free_pixel_memory(larger);
}

TEST(PixelMemory, PooledMemoryIsNeverAnArenas)
{
    // What outlives a frame (libdeflate's compressors) is never taken from
    // an arena, which goes with its frame; the arena serves the next plane.
    PixelArena arena(size_t(4) << 20);
    const auto in_arena = [&](const void* p) {
        const auto* q = static_cast<const unsigned char*>(p);
        return q >= arena.begin() && q < arena.begin() + arena.size();
    };
    const PixelArena::Use use(arena);
    void* pooled = allocate_pooled_memory(size_t(300) << 10);
    void* plane = allocate_plane_memory(size_t(300) << 10);
    ASSERT_NE(pooled, nullptr);
    EXPECT_FALSE(in_arena(pooled));
    EXPECT_TRUE(in_arena(plane));
    free_pixel_memory(pooled);
    free_pixel_memory(plane);
}

TEST(PixelMemory, AnArenaServesItsThreadWhileInUseAndOutlivesWhatItGave)
{
    // Planes taken while a Use lives come from the arena, one after
    // another; freeing them is a no-op; past its room, and without a Use,
    // memory is allocated as ever (and freed as ever); the arena's own
    // block, freed with it, goes back to the cache.
    PixelArena arena(size_t(4) << 20);
    void *a = nullptr, *b = nullptr, *spill = nullptr;
    {
        const PixelArena::Use use(arena);
        a = allocate_pixel_memory(size_t(1) << 20);
        b = allocate_pixel_memory(size_t(300) << 10);
        spill = allocate_pixel_memory(size_t(8) << 20);
    }
    void* outside = allocate_pixel_memory(size_t(300) << 10);
    const auto in_arena = [&](const void* p) {
        const auto* q = static_cast<const unsigned char*>(p);
        return q >= arena.begin() && q < arena.begin() + arena.size();
    };
    EXPECT_EQ(a, static_cast<void*>(arena.begin()));
    EXPECT_TRUE(in_arena(b));
    EXPECT_GE(static_cast<unsigned char*>(b),
              static_cast<unsigned char*>(a) + (size_t(1) << 20));
    EXPECT_FALSE(in_arena(spill)) << "past the arena's room";
    EXPECT_FALSE(in_arena(outside)) << "without a Use";
    EXPECT_GE(arena.used(), (size_t(1) << 20) + (size_t(300) << 10));
    // Written, given back to the system, read again as zeros.
    std::memset(a, 0x7f, size_t(1) << 20);
    release_pixel_memory(arena.begin(), arena.begin() + (size_t(2) << 20),
                         arena.size());
    EXPECT_EQ(static_cast<unsigned char*>(a)[0], 0);
    // Freeing the first plane, which has the arena block's address, must
    // not hand that block to the next request of its size.
    free_pixel_memory(a);
    free_pixel_memory(b);
    free_pixel_memory(spill);
    free_pixel_memory(outside);
    void* next = allocate_pixel_memory(arena.size());
    EXPECT_FALSE(in_arena(next))
        << "the cache took the arena's block while the arena lives";
    free_pixel_memory(next);
}

TEST(PixelMemory, PlanesAndScratchArePackedIntoSharedHugePages)
{
    // Strip planes and the passes' scratch (16 KB to 8 MB) are packed one
    // after another, not each rounded up to whole huge pages; a freed one
    // comes back, with its pages, for the next request of its size only.
    if (!plane_memory_is_packed())
        GTEST_SKIP() << "not packed in this build (AddressSanitizer)";
    const size_t plane = size_t(300) << 10, packed = size_t(304) << 10;
    auto* a = static_cast<unsigned char*>(allocate_plane_memory(plane));
    auto* b = static_cast<unsigned char*>(allocate_plane_memory(plane));
    auto* c = static_cast<unsigned char*>(allocate_plane_memory(plane));
    // Three blocks straddle at most one chunk's end.
    EXPECT_TRUE(b == a + packed || c == b + packed)
        << "blocks not packed one after another (rounded up?)";
    std::memset(a, 0x5a, plane);
    free_pixel_memory(a);
    void* other = allocate_plane_memory(plane * 2);
    EXPECT_NE(other, static_cast<void*>(a));
    void* again = allocate_plane_memory(plane);
    EXPECT_EQ(again, static_cast<void*>(a));
    EXPECT_EQ(static_cast<unsigned char*>(again)[plane - 1], 0x5a);
    // A worker's small scratch is packed too (malloc would give a thread
    // arena's fresh 4 KB pages): carved in 16 KB granules from chunks of
    // huge pages, where malloc's blocks are 16-byte aligned.
    void* scratch = allocate_plane_memory(20000);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(scratch) % (size_t(16) << 10), 0u)
        << "a 20 KB block not packed";
    free_pixel_memory(scratch);
    // Below and above the packed sizes: as allocate_pixel_memory.
    void* small = allocate_plane_memory(1000);
    void* large = allocate_plane_memory(size_t(9) << 20);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(large) % (size_t(2) << 20), 0u);
    for (void* p : {again, static_cast<void*>(b), static_cast<void*>(c), other,
                    small, large})
        free_pixel_memory(p);
    // A scratch vector is value-initialised, wherever its memory was.
    ScratchVector<float> zeros(plane / sizeof(float));
    EXPECT_TRUE(std::all_of(zeros.begin(), zeros.end(),
                            [](float v) { return v == 0.0f; }));
}
