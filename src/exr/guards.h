// comicpass: checks of an EXR file's first bytes and headers (internal).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace comicpass {

/// `read(offset, n, dst)` copies up to n bytes of the file at offset and
/// returns how many it could.
using ReadCallback = std::function<size_t(uint64_t, size_t, char*)>;

/// Throw an Error naming `name` unless its first `n` bytes start with the
/// EXR magic number; the message says what the file looks like instead.
void check_magic(const std::string& name, const unsigned char* bytes, size_t n);

/// What the header checks found out about a file that passed them.
struct HeaderFacts {
    /// A luminance/chroma image (Y with subsampled RY and BY, as cameras
    /// and OpenEXR's RGBA interface write them), which only OpenEXR's RGBA
    /// interface reconstructs as RGB.
    bool luminance_chroma = false;
};

/// Every check of the headers before OpenEXR's readers see the file: declared
/// attribute sizes against the bytes that exist, channel pixel types as
/// OpenEXR itself parses them, and subsampled channels (only a
/// luminance/chroma image may have them). A file OpenEXR can parse
/// otherwise passes; its own reader reports truncation and other damage.
/// Data windows of more than `max_pixels` pixels, and those whose chunk
/// offset table could not fit in the file, are refused here, before any
/// reader allocates by them.
HeaderFacts check_header(const std::string& name, uint64_t total,
                         const ReadCallback& read, size_t max_pixels);

/// A luminance/chroma file as an RGBA EXR in memory (half, ZIP, the same
/// header attributes), converted by OpenEXR's RGBA interface.
std::vector<unsigned char> luminance_chroma_to_rgba(const std::string& name,
                                                    uint64_t total,
                                                    const ReadCallback& read);

} // namespace comicpass
