// comicpass: OpenEXR's ZIP and ZIPS chunks undone in one pass over the
// inflated bytes.
#pragma once

#include <cstddef>
#include <cstdint>

struct libdeflate_decompressor;

namespace comicpass {

/// OpenEXR's ZIP filter undone in the order of the chunk's bytes, range by
/// range: the next `n` bytes written to `out` (take) or passed over
/// (skip), so a reader that needs a few channels of each line writes only
/// theirs. `inflated` (`size` bytes) is as for undo_exr_zip_filter and must
/// outlive it; every range but the last is of an even length.
class ZipUnfilter {
public:
    ZipUnfilter(const uint8_t* inflated, size_t size);
    void take(size_t n, uint8_t* out);
    void skip(size_t n);

private:
    const uint8_t* m_a; // the even bytes' differences
    const uint8_t* m_b; // the odd bytes'
    size_t m_half, m_odd;
    size_t m_i = 0; // pairs done
    uint8_t m_sa = 0, m_sb = 0;
};

/// OpenEXR's ZIP filter undone: `inflated` (`size` bytes, the zlib stream
/// inflated) holds the bytes' differences (each +128 from the one before,
/// the first as it is), the even bytes' in its first half and the odd
/// bytes' in its second; `out` gets the bytes. The same bytes as OpenEXR's
/// predictor and interleave, 16 at a time.
void undo_exr_zip_filter(const uint8_t* inflated, size_t size, uint8_t* out);

/// A whole ZIP/ZIPS chunk: inflate the zlib stream `packed` into
/// `scratch` (`out_size` bytes) with libdeflate, then undo the filter into
/// `out`, which must fill exactly `out_size` bytes. False for a stream that
/// is corrupt or of another size.
bool undo_exr_zip(libdeflate_decompressor* inflater, const uint8_t* packed,
                  size_t packed_size, uint8_t* scratch, uint8_t* out,
                  size_t out_size);

/// libdeflate's compressors and decompressors given their memory by
/// allocate_pooled_memory(): a thread's compressor (hundreds of KB of
/// tables) is otherwise fresh memory from malloc, faulted in 4 KB at a
/// time on every thread that compresses (docs/PERFORMANCE.md). For the
/// whole process: call once, before anything uses libdeflate.
void give_libdeflate_pooled_memory();

} // namespace comicpass
