// comicpass: PNG written with libpng, so a preview never loads OpenImageIO.
// The file carries what OpenImageIO's PNG writer gave it (pHYs for the
// pixel aspect, oFFs, the Software and colour-space text) plus the colour
// chunk its display calls for (color_chunk_for()).
#include "output/display_output.h"

#include <csetjmp>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <png.h>

#include "output/output_file.h"
#include "util/text.h"

namespace comicpass {

namespace {

// libpng reports errors by longjmp; the message is kept here and thrown as
// an exception once control is back in C++ frames with nothing to unwind.
struct PngErrorState {
    char message[256] = {};
    OutputFile* file = nullptr;
    std::vector<unsigned char>* memory = nullptr; ///< instead of `file`
    bool write_failed = false; ///< the file's failure, not libpng's

    std::string why() const
    {
        return write_failed ? message : std::string("libpng: ") + message;
    }
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message)
{
    auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
    std::snprintf(state->message, sizeof(state->message), "%s", message);
    png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

// libpng's writes, into the OutputFile; a failure leaves the callback as
// libpng's error, after the exception is gone.
void on_png_write(png_structp png, png_bytep data, size_t bytes)
{
    auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
    bool failed = false;
    try {
        if (state->memory)
            state->memory->insert(state->memory->end(), data, data + bytes);
        else
            state->file->write(data, bytes);
    } catch (const std::exception& e) {
        std::snprintf(state->message, sizeof(state->message), "%s", e.what());
        failed = state->write_failed = true;
    }
    if (failed)
        png_longjmp(png, 1);
}

void on_png_flush(png_structp) {}

// What a PNG reader is told about the encoding: an sRGB display gets the
// sRGB chunk, a Rec.1886 one its 2.4 gamma, anything else (Raw, a user's
// config) only the colour space's name in the text.
enum class ColorChunk { None, Srgb, Gamma24 };

ColorChunk color_chunk_for(const std::string& display_colorspace)
{
    const std::string name = text::lower(display_colorspace);
    if (name.find("linear") != std::string::npos ||
        name.find("raw") != std::string::npos)
        return ColorChunk::None;
    if (name.find("srgb") != std::string::npos)
        return ColorChunk::Srgb;
    if (name.find("1886") != std::string::npos)
        return ColorChunk::Gamma24;
    return ColorChunk::None;
}

// libpng's state, released however the writer ends (a constructor that
// throws included).
struct PngHandles {
    ~PngHandles()
    {
        if (png)
            png_destroy_write_struct(&png, info ? &info : nullptr);
    }
    png_structp png = nullptr;
    png_infop info = nullptr;
};

// The rows libpng is handed: big-endian for 16 bits, as PNG stores them.
class PngOutput final : public DisplayOutput {
public:
    explicit PngOutput(const DisplayImage& image)
        : m_image(image),
          m_row_bytes(size_t(image.width) * size_t(image.channels) *
                      size_t(image.bits / 8)),
          m_error{{}, image.file, image.memory, false}
    {
        m_h.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &m_error,
                                          on_png_error, on_png_warning);
        if (m_h.png)
            m_h.info = png_create_info_struct(m_h.png);
        if (!m_h.png || !m_h.info)
            throw std::runtime_error("libpng could not start a PNG");
        if (!write_header())
            throw std::runtime_error(m_error.why());
    }

    void write_rows(int y0, int y1, const void* pixels) override
    {
        if (!write_png_rows(y1 - y0, static_cast<const unsigned char*>(pixels)))
            throw std::runtime_error(m_error.why());
    }

    void close() override
    {
        if (!write_end())
            throw std::runtime_error(m_error.why());
    }

private:
    // Each of these runs libpng under its own setjmp, with no C++ object
    // in the frame for the longjmp to skip.
    bool write_header()
    {
        if (setjmp(png_jmpbuf(m_h.png)))
            return false;
        png_set_write_fn(m_h.png, nullptr, on_png_write, on_png_flush);
        png_set_IHDR(m_h.png, m_h.info, png_uint_32(m_image.width),
                     png_uint_32(m_image.height), m_image.bits,
                     m_image.channels == 4 ? PNG_COLOR_TYPE_RGB_ALPHA
                                           : PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                     PNG_FILTER_TYPE_DEFAULT);
        png_set_oFFs(m_h.png, m_h.info, 0, 0, PNG_OFFSET_PIXEL);
        // The pixel aspect as the ratio of the two densities, in no unit.
        png_set_pHYs(m_h.png, m_h.info, 100,
                     png_uint_32(100.0f * m_image.pixel_aspect),
                     PNG_RESOLUTION_UNKNOWN);
        switch (color_chunk_for(m_image.colorspace)) {
        case ColorChunk::Srgb:
            png_set_sRGB(m_h.png, m_h.info, PNG_sRGB_INTENT_PERCEPTUAL);
            break;
        case ColorChunk::Gamma24:
            png_set_gAMA_fixed(m_h.png, m_h.info, 41667); // 1/2.4
            break;
        case ColorChunk::None:
            break;
        }
        png_text text[2] = {};
        text[0].compression = text[1].compression = PNG_TEXT_COMPRESSION_NONE;
        text[0].key = const_cast<char*>("Software");
        text[0].text = const_cast<char*>(m_image.software.c_str());
        text[1].key = const_cast<char*>("oiio:ColorSpace");
        text[1].text = const_cast<char*>(m_image.colorspace.c_str());
        png_set_text(m_h.png, m_h.info, text, 2);
        // Comic frames are flat colour and hard edges, which deflate
        // packs best unfiltered; libpng's per-row filter search is also
        // most of its time (docs/PERFORMANCE.md).
        png_set_filter(m_h.png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
        png_write_info(m_h.png, m_h.info);
        if (m_image.bits == 16 && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__)
            png_set_swap(m_h.png);
        return true;
    }

    bool write_png_rows(int rows, const unsigned char* pixels)
    {
        if (setjmp(png_jmpbuf(m_h.png)))
            return false;
        for (int y = 0; y < rows; ++y)
            png_write_row(m_h.png, pixels + size_t(y) * m_row_bytes);
        return true;
    }

    bool write_end()
    {
        if (setjmp(png_jmpbuf(m_h.png)))
            return false;
        png_write_end(m_h.png, m_h.info);
        return true;
    }

    DisplayImage m_image;
    size_t m_row_bytes;
    PngErrorState m_error;
    PngHandles m_h;
};

} // namespace

std::unique_ptr<DisplayOutput> open_png_output(const DisplayImage& image)
{
    return std::make_unique<PngOutput>(image);
}

} // namespace comicpass
