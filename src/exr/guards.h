// comicpass: checks of an EXR file's bytes and headers against hostile
// values, made through the file's one ByteSource before anything is
// allocated on their word (internal). They refuse; they build nothing:
// every header comicpass uses is OpenEXR Core's parse (exr/core_file.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <openexr.h>

#include "exr/byte_source.h"

namespace comicpass {

/// Throw an Error naming `name` unless its first `n` bytes start with the
/// EXR magic number; the message says what the file looks like instead.
void check_magic(const std::string& name, const unsigned char* bytes, size_t n);

/// Before Core parses the headers: every attribute's declared size against
/// the bytes that exist, so a corrupt size field cannot make a reader
/// allocate gigabytes for one attribute. A file that passes may still be
/// damaged otherwise; Core reports that.
void check_declared_sizes(const ByteSource& source);

/// A data or display window against the limit on pixels: an input Error
/// saying which window of which part, and how to raise the limit.
void check_window_pixels(const std::string& name, int part, const char* window,
                         int64_t width, int64_t height, size_t max_pixels);

/// How large an EXR arriving on a stream may be, from its header alone:
/// each part's raw pixels (tiled: four times, for every mip and rip
/// level; deep: 256 samples a pixel), its chunk table and chunk headers,
/// and some slack, since a compressed chunk is never stored larger than
/// raw. Zero while `bytes` holds less than the whole header. Throws an
/// input Error for a window past `max_pixels`, or a header that says
/// nothing of a part's pixels.
uint64_t stream_size_bound(const std::string& name, const unsigned char* bytes,
                           size_t n, size_t max_pixels);

/// What the checks of the parsed headers found out about a file.
struct HeaderFacts {
    /// A luminance/chroma image (Y with subsampled RY and BY, as cameras
    /// and OpenEXR's RGBA interface write them), which only OpenEXR's RGBA
    /// interface reconstructs as RGB.
    bool luminance_chroma = false;
};

/// After Core parsed the headers, before any chunk is read: each part's
/// data window (positive, at most `max_pixels`), its chunk offset table
/// against the file's `total` bytes, its channels' pixel types, and
/// subsampled channels (only a single-part luminance/chroma image may
/// have them).
HeaderFacts check_parts(const std::string& name, uint64_t total,
                        exr_const_context_t core, size_t max_pixels);

/// A luminance/chroma file as an RGBA EXR in memory (half, ZIP, the same
/// header attributes), converted by OpenEXR's RGBA interface from the
/// file's bytes.
std::vector<unsigned char>
luminance_chroma_to_rgba(std::shared_ptr<const ByteSource> source);

} // namespace comicpass
