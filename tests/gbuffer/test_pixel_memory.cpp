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
