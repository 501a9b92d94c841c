// comicpass: OpenEXR's ZIP and ZIPS chunks undone in one pass over the
// inflated bytes.
#pragma once

#include <cstddef>
#include <cstdint>

struct libdeflate_decompressor;

namespace comicpass {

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

} // namespace comicpass
