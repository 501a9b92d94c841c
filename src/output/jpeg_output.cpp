// comicpass: JPEG written with libjpeg-turbo, so a preview never loads
// OpenImageIO. The encoder settings and the markers are those OpenImageIO's
// JPEG writer used (libjpeg's defaults at the quality asked for, 4:2:0, a
// JFIF header, the Software name in Exif and IPTC), so files read back the
// same, pixel for pixel.
#include "output/display_output.h"

#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <jpeglib.h>

#include "output/output_file.h"

namespace comicpass {

namespace {

struct JpegErrorState {
    jpeg_error_mgr manager;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX] = {};
    char write_failure[256] = {}; ///< the file's failure, not libjpeg's

    std::string why() const
    {
        return write_failure[0] ? write_failure
                                : std::string("libjpeg: ") + message;
    }
};

// libjpeg's default error_exit ends the process; this one returns to the
// setjmp of the call in progress with the library's message kept.
[[noreturn]] void on_jpeg_error(j_common_ptr cinfo)
{
    auto* state = reinterpret_cast<JpegErrorState*>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, state->message);
    std::longjmp(state->jump, 1);
}

// libjpeg's output, a buffer at a time into the OutputFile.
struct JpegDestination {
    jpeg_destination_mgr manager;
    OutputFile* file = nullptr;
    JOCTET buffer[65536];
};

void on_jpeg_start(j_compress_ptr cinfo)
{
    auto* dest = reinterpret_cast<JpegDestination*>(cinfo->dest);
    dest->manager.next_output_byte = dest->buffer;
    dest->manager.free_in_buffer = sizeof(dest->buffer);
}

// A failure leaves the callback as libjpeg's error, after the exception
// is gone.
void write_jpeg_bytes(j_compress_ptr cinfo, size_t bytes)
{
    auto* dest = reinterpret_cast<JpegDestination*>(cinfo->dest);
    auto* state = reinterpret_cast<JpegErrorState*>(cinfo->err);
    bool failed = false;
    try {
        dest->file->write(dest->buffer, bytes);
    } catch (const std::exception& e) {
        std::snprintf(state->write_failure, sizeof(state->write_failure), "%s",
                      e.what());
        failed = true;
    }
    if (failed)
        std::longjmp(state->jump, 1);
}

boolean on_jpeg_buffer_full(j_compress_ptr cinfo)
{
    write_jpeg_bytes(cinfo, sizeof(JpegDestination::buffer));
    on_jpeg_start(cinfo);
    return TRUE;
}

void on_jpeg_end(j_compress_ptr cinfo)
{
    auto* dest = reinterpret_cast<JpegDestination*>(cinfo->dest);
    write_jpeg_bytes(cinfo,
                     sizeof(dest->buffer) - dest->manager.free_in_buffer);
}

void put_le(std::vector<JOCTET>& out, uint32_t value, int bytes)
{
    for (int i = 0; i < bytes; ++i)
        out.push_back(JOCTET((value >> (8 * i)) & 0xff));
}

// APP1: an Exif block, little-endian TIFF, one IFD holding Software.
std::vector<JOCTET> exif_software(const std::string& software)
{
    std::vector<JOCTET> value(software.begin(), software.end());
    value.push_back(0);
    if (value.size() % 2)
        value.push_back(0); // TIFF values start on a word boundary
    const uint32_t value_offset = 8, ifd_offset = 8 + uint32_t(value.size());
    std::vector<JOCTET> out = {'E', 'x', 'i', 'f', 0, 0, 'I', 'I', 42, 0};
    put_le(out, ifd_offset, 4);
    out.insert(out.end(), value.begin(), value.end());
    put_le(out, 1, 2);      // one entry
    put_le(out, 0x0131, 2); // Software
    put_le(out, 2, 2);      // ASCII
    put_le(out, uint32_t(software.size() + 1), 4);
    put_le(out, value_offset, 4);
    put_le(out, 0, 4); // no next IFD
    return out;
}

// APP13: a Photoshop IPTC block, record 2:65 (Originating Program).
std::vector<JOCTET> iptc_program(const std::string& software)
{
    const std::string head = std::string("Photoshop 3.0") + '\0' + "8BIM";
    std::vector<JOCTET> out(head.begin(), head.end());
    const size_t length = std::min<size_t>(software.size(), 0x7fff);
    const size_t block = 5 + length;
    const JOCTET resource[] = {0x04,
                               0x04,
                               0,
                               0, // IPTC-NAA, empty name
                               JOCTET(block >> 24),
                               JOCTET(block >> 16),
                               JOCTET(block >> 8),
                               JOCTET(block)};
    out.insert(out.end(), std::begin(resource), std::end(resource));
    const JOCTET tag[] = {0x1c, 2, 65, JOCTET(length >> 8), JOCTET(length)};
    out.insert(out.end(), std::begin(tag), std::end(tag));
    out.insert(out.end(), software.begin(), software.begin() + long(length));
    if (block % 2)
        out.push_back(0);
    return out;
}

struct JpegHandles {
    ~JpegHandles()
    {
        if (created)
            jpeg_destroy_compress(&cinfo);
    }
    jpeg_compress_struct cinfo = {};
    bool created = false;
};

class JpegOutput final : public DisplayOutput {
public:
    explicit JpegOutput(const DisplayImage& image)
        : m_row_bytes(size_t(image.width) * 3),
          m_exif(exif_software(image.software)),
          m_iptc(iptc_program(image.software))
    {
        m_destination.manager.init_destination = on_jpeg_start;
        m_destination.manager.empty_output_buffer = on_jpeg_buffer_full;
        m_destination.manager.term_destination = on_jpeg_end;
        m_destination.file = image.file;
        if (image.channels != 3 || image.bits != 8)
            throw std::runtime_error("JPEG holds 8-bit RGB only");
        m_h.cinfo.err = jpeg_std_error(&m_error.manager);
        m_error.manager.error_exit = on_jpeg_error;
        if (!start(image))
            throw std::runtime_error(m_error.why());
    }

    void write_rows(int y0, int y1, const void* pixels) override
    {
        if (!write_jpeg_rows(y1 - y0, static_cast<const JOCTET*>(pixels)))
            throw std::runtime_error(m_error.why());
    }

    void close() override
    {
        if (!finish())
            throw std::runtime_error(m_error.why());
    }

private:
    // Each of these runs libjpeg under its own setjmp, with no C++ object
    // in the frame for the longjmp to skip.
    bool start(const DisplayImage& image)
    {
        jpeg_compress_struct& c = m_h.cinfo;
        if (setjmp(m_error.jump))
            return false;
        jpeg_create_compress(&c);
        m_h.created = true;
        c.dest = &m_destination.manager;
        c.image_width = JDIMENSION(image.width);
        c.image_height = JDIMENSION(image.height);
        c.input_components = 3;
        c.in_color_space = JCS_RGB;
        jpeg_set_defaults(&c);
        jpeg_set_quality(&c, image.quality, TRUE);
        // No unit: the two densities give the pixel aspect.
        c.density_unit = 0;
        c.X_density = 72;
        c.Y_density = UINT16(72.0f * image.pixel_aspect + 0.5f);
        c.write_JFIF_header = TRUE;
        jpeg_start_compress(&c, TRUE);
        jpeg_write_marker(&c, JPEG_APP0 + 1, m_exif.data(),
                          unsigned(m_exif.size()));
        jpeg_write_marker(&c, JPEG_APP0 + 13, m_iptc.data(),
                          unsigned(m_iptc.size()));
        return true;
    }

    bool write_jpeg_rows(int rows, const JOCTET* pixels)
    {
        if (setjmp(m_error.jump))
            return false;
        for (int y = 0; y < rows; ++y) {
            JSAMPROW row =
                const_cast<JOCTET*>(pixels + size_t(y) * m_row_bytes);
            jpeg_write_scanlines(&m_h.cinfo, &row, 1);
        }
        return true;
    }

    bool finish()
    {
        if (setjmp(m_error.jump))
            return false;
        jpeg_finish_compress(&m_h.cinfo);
        return true;
    }

    size_t m_row_bytes;
    std::vector<JOCTET> m_exif, m_iptc;
    JpegErrorState m_error;
    JpegDestination m_destination;
    JpegHandles m_h;
};

} // namespace

std::unique_ptr<DisplayOutput> open_jpeg_output(const DisplayImage& image)
{
    return std::make_unique<JpegOutput>(image);
}

} // namespace comicpass
