// comicpass: zlib's one-shot compress2()/compress()/uncompress(), done by
// libdeflate.
//
// OpenEXR 3.1 compresses and decompresses every ZIP chunk through these
// three zlib calls (OpenEXR 3.2 moved to libdeflate itself). Decoding a
// ZIP G-buffer is most of comicpass's run time, and libdeflate inflates
// faster than zlib 1.2 (docs/PERFORMANCE.md). These definitions are
// exported from the executable, which comes first in the dynamic linker's
// search order, so OpenEXR (and any other library in the process) binds to
// them instead of zlib's. The results are the same bytes for
// decompression, and a valid zlib stream for compression; anything
// libdeflate cannot do within the caller's buffer, and every stream it
// refuses, goes to zlib itself, so each call's result code is zlib's.
#include <dlfcn.h>

#include <array>
#include <memory>

#include <libdeflate.h>
#include <zlib.h>

namespace {

struct FreeDecompressor {
    void operator()(libdeflate_decompressor* d) const
    {
        libdeflate_free_decompressor(d);
    }
};
struct FreeCompressor {
    void operator()(libdeflate_compressor* c) const
    {
        libdeflate_free_compressor(c);
    }
};

libdeflate_decompressor* thread_decompressor()
{
    thread_local std::unique_ptr<libdeflate_decompressor, FreeDecompressor> d(
        libdeflate_alloc_decompressor());
    return d.get();
}

libdeflate_compressor* thread_compressor(int level)
{
    thread_local std::array<
        std::unique_ptr<libdeflate_compressor, FreeCompressor>, 10>
        c;
    auto& slot = c[size_t(level)];
    if (!slot)
        slot.reset(libdeflate_alloc_compressor(level));
    return slot.get();
}

using Compress2 = int (*)(Bytef*, uLongf*, const Bytef*, uLong, int);
using Uncompress = int (*)(Bytef*, uLongf*, const Bytef*, uLong);

// zlib's own uncompress(), for the streams libdeflate refuses: only zlib
// knows which of its codes a damaged or truncated stream gets (Z_BUF_ERROR
// for one cut short once the output is full, Z_DATA_ERROR otherwise), and
// what it leaves in *dest_len.
int zlib_uncompress(Bytef* dest, uLongf* dest_len, const Bytef* source,
                    uLong source_len)
{
    static const auto real =
        reinterpret_cast<Uncompress>(dlsym(RTLD_NEXT, "uncompress"));
    return real ? real(dest, dest_len, source, source_len) : Z_DATA_ERROR;
}

int zlib_compress2(Bytef* dest, uLongf* dest_len, const Bytef* source,
                   uLong source_len, int level)
{
    static const auto real =
        reinterpret_cast<Compress2>(dlsym(RTLD_NEXT, "compress2"));
    return real ? real(dest, dest_len, source, source_len, level)
                : Z_STREAM_ERROR;
}

} // namespace

extern "C" {

int uncompress(Bytef* dest, uLongf* dest_len, const Bytef* source,
               uLong source_len)
{
    libdeflate_decompressor* d = thread_decompressor();
    if (!d)
        return Z_MEM_ERROR;
    size_t actual = 0;
    if (libdeflate_zlib_decompress(d, source, source_len, dest, *dest_len,
                                   &actual) == LIBDEFLATE_SUCCESS) {
        *dest_len = uLongf(actual);
        return Z_OK;
    }
    return zlib_uncompress(dest, dest_len, source, source_len);
}

int compress2(Bytef* dest, uLongf* dest_len, const Bytef* source,
              uLong source_len, int level)
{
    // zlib's levels are 0 (store) to 9; 0 and anything unusual stay zlib's.
    if (level == Z_DEFAULT_COMPRESSION)
        level = 6;
    libdeflate_compressor* c =
        level >= 1 && level <= 9 ? thread_compressor(level) : nullptr;
    if (c) {
        const size_t n =
            libdeflate_zlib_compress(c, source, source_len, dest, *dest_len);
        if (n > 0) {
            *dest_len = uLongf(n);
            return Z_OK;
        }
    }
    // Did not fit (libdeflate's worst case can exceed zlib's compressBound).
    return zlib_compress2(dest, dest_len, source, source_len, level);
}

int compress(Bytef* dest, uLongf* dest_len, const Bytef* source,
             uLong source_len)
{
    return compress2(dest, dest_len, source, source_len, Z_DEFAULT_COMPRESSION);
}

} // extern "C"
