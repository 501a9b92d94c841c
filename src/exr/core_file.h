// comicpass: an input file as OpenEXR's Core C API reads it (internal).
// Decoding goes chunk by chunk on our own threads, unpacking only the
// channels the plan reads, which OpenEXR's C++ reader cannot do.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <openexr.h>

#include "gbuffer/gbuffer_file.h"

namespace comicpass {

struct GBufferFile::CoreReader {
    exr_context_t context = nullptr;
    const unsigned char* bytes = nullptr; // in-memory input
    size_t size = 0;

    CoreReader() = default;
    CoreReader(const CoreReader&) = delete;
    CoreReader& operator=(const CoreReader&) = delete;
    ~CoreReader()
    {
        if (context)
            exr_finish(&context);
    }

    /// The file at `path`, or `size` bytes at `bytes` when not null
    /// (`path` then only names it); null when Core cannot open it.
    static std::unique_ptr<CoreReader>
    open(const std::string& path, const unsigned char* bytes, size_t size);
};

/// Rows [y0, y1) of channels [chbegin, chend) of part `part` through
/// Core C, pixel-interleaved (each channel in its own type, or all as
/// `as`). `usable` is false when
/// Core cannot read those channels (the caller reads them another way);
/// an empty result with `error` set when a chunk is damaged.
std::vector<unsigned char>
read_rows_through_core(const GBufferFile::CoreReader& core,
                       const PartHeader& header, int part, int y0, int y1,
                       int chbegin, int chend, std::optional<SampleType> as,
                       std::string& error, bool& usable);

} // namespace comicpass
