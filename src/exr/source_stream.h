// comicpass: a ByteSource as an OpenEXR C++ input stream (internal), for
// the two jobs that library still does: reconstructing a luminance/chroma
// image as RGBA, and decoding the codecs OpenEXR Core 3.1 cannot.
#pragma once

#include <cstdint>
#include <memory>

#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfIO.h>

#include "exr/byte_source.h"

namespace comicpass {

class SourceStream final : public Imf::IStream {
public:
    explicit SourceStream(std::shared_ptr<const ByteSource> source)
        : Imf::IStream(source->name().c_str()), m_source(std::move(source))
    {
    }
    // Never memory-mapped: OpenEXR's C++ library then reads a chunk in
    // place, as many bytes as its pixels take whatever size it declares,
    // so a short chunk at the end would be read past the bytes. Copied
    // into its own buffer, sized for the largest chunk, it is read within.
    bool isMemoryMapped() const override { return false; }
    bool read(char c[], int n) override
    {
        if (n < 0 || m_source->read(m_pos, size_t(n), c) != size_t(n))
            throw Iex::InputExc("Unexpected end of file.");
        m_pos += uint64_t(n);
        return m_pos < m_source->size();
    }
    uint64_t tellg() override { return m_pos; }
    void seekg(uint64_t pos) override { m_pos = pos; }

private:
    std::shared_ptr<const ByteSource> m_source;
    uint64_t m_pos = 0;
};

} // namespace comicpass
