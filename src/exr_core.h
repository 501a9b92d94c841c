// comicpass: an input file as OpenEXR's Core C API reads it (internal).
// Decoding goes chunk by chunk on our own threads, unpacking only the
// channels the plan reads, which OpenImageIO's reader cannot do.
#pragma once

#include <memory>
#include <string>

#include <openexr.h>

#include <comicpass/gbuffer_reader.h>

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

} // namespace comicpass
