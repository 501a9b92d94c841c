// comicpass: an EXR file as OpenEXR's Core C API parses it (internal).
// Core is the one parser of the file's headers, attributes and chunk
// layout: every part header comicpass uses is built from its parse, read
// through the file's one ByteSource.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <openexr.h>

#include "exr/byte_source.h"
#include "exr/part_header.h"

namespace comicpass {

class CoreFile {
public:
    /// Parse the headers of `source`. Throws an input Error naming the file,
    /// with Core's reason, when they cannot be parsed.
    explicit CoreFile(std::shared_ptr<const ByteSource> source);
    ~CoreFile();
    CoreFile(const CoreFile&) = delete;
    CoreFile& operator=(const CoreFile&) = delete;

    exr_const_context_t context() const { return m_context; }
    const ByteSource& source() const { return *m_source; }
    int part_count() const;
    /// Part `part` as Core parsed it: windows, channels, tiles, name, view,
    /// deep or not, and every attribute.
    PartHeader part_header(int part) const;

    /// What Core's callbacks are given: the bytes, and its last message.
    struct Reading {
        const ByteSource* source;
        std::string message;
        bool opening; ///< the headers are being parsed: keep Core's message
    };

private:
    std::shared_ptr<const ByteSource> m_source;
    std::unique_ptr<Reading> m_reading;
    exr_context_t m_context = nullptr;
};

/// Rows [y0, y1) of channels [chbegin, chend) of part `part` through
/// Core C, pixel-interleaved (each channel in its own type, or all as
/// `as`). `usable` is false when Core cannot read those channels (the
/// caller reads them another way); an empty result with `error` set when a
/// chunk is damaged.
std::vector<unsigned char>
read_rows_through_core(const CoreFile& core, const PartHeader& header, int part,
                       int y0, int y1, int chbegin, int chend,
                       std::optional<SampleType> as, std::string& error,
                       bool& usable);

/// Part `part` of `core`'s file re-written in memory as a single-part EXR
/// of its own: a header Core writes from its own parse, and the chunks'
/// bytes as they are. OpenEXR's C++ library decodes the codecs Core 3.1
/// cannot from it, so it only ever sees a header Core wrote, and cannot
/// lay the pixels out otherwise than Core does. Empty, with `error` saying
/// why, when a chunk cannot be read.
std::vector<unsigned char> rewrap_part(const CoreFile& core, int part,
                                       std::string& error);

/// Core's context settings for writing an EXR into `bytes`, grown as Core
/// writes; Core's own messages are dropped (the caller reports its result
/// codes).
exr_context_initializer_t memory_writer(std::vector<unsigned char>& bytes);

} // namespace comicpass
