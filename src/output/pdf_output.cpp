// comicpass: PDF, written by cairo in a module of its own (comicpass_pdf.so,
// loaded the first time a PDF is written, so no other run loads cairo and
// its libraries): the frame's fills as an image under its lines as filled
// paths, a transparency group per object. One pixel is one point.
#include <cstdio>
#include <stdexcept>
#include <string>

#include <cairo-pdf.h>
#include <cairo.h>

#include "output/display_output.h"
#include "output/output_file.h"

namespace comicpass {

namespace {

class PdfOutput final : public DisplayOutput {
public:
    explicit PdfOutput(const DisplayImage& image) : m_image(image)
    {
        if (image.channels != 4 || image.bits != 8)
            throw std::runtime_error("PDF embeds 8-bit RGBA rows");
        m_fills = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, image.width,
                                             image.height);
        check(cairo_surface_status(m_fills), "the image");
    }
    ~PdfOutput() override { cairo_surface_destroy(m_fills); }
    PdfOutput(const PdfOutput&) = delete;
    PdfOutput& operator=(const PdfOutput&) = delete;

    void write_rows(int y0, int y1, const void* pixels) override
    {
        // cairo's ARGB32: premultiplied, one native-endian 32-bit word.
        cairo_surface_flush(m_fills);
        unsigned char* data = cairo_image_surface_get_data(m_fills);
        const int stride = cairo_image_surface_get_stride(m_fills);
        const auto* in = static_cast<const unsigned char*>(pixels);
        for (int y = y0; y < y1; ++y) {
            auto* row =
                reinterpret_cast<uint32_t*>(data + size_t(y) * size_t(stride));
            for (int x = 0; x < m_image.width; ++x, in += 4) {
                const uint32_t a = in[3];
                const auto pre = [&](uint32_t c) {
                    return (c * a + 127) / 255;
                };
                row[x] =
                    a << 24 | pre(in[0]) << 16 | pre(in[1]) << 8 | pre(in[2]);
            }
        }
        cairo_surface_mark_dirty(m_fills);
    }

    void set_lines(VectorLines lines) override { m_lines = std::move(lines); }

    void close() override
    {
        cairo_surface_t* pdf = cairo_pdf_surface_create_for_stream(
            on_write, this, m_image.width, m_image.height);
        cairo_pdf_surface_set_metadata(pdf, CAIRO_PDF_METADATA_CREATOR,
                                       m_image.software.c_str());
        // cairo wants ISO 8601; without a date it writes the clock's.
        std::string date = m_image.datetime;
        if (date.size() == 19) {
            date[4] = date[7] = '-';
            date[10] = 'T';
            cairo_pdf_surface_set_metadata(pdf, CAIRO_PDF_METADATA_CREATE_DATE,
                                           date.c_str());
        }
        cairo_t* cr = cairo_create(pdf);
        if (!m_image.lines_only) {
            cairo_set_source_surface(cr, m_fills, 0, 0);
            cairo_paint(cr);
        }
        cairo_set_fill_rule(cr, CAIRO_FILL_RULE_WINDING);
        for (const VectorLines::Group& group : m_lines.groups) {
            // Drawn opaque in a group, laid with the opacity: strokes that
            // overlap do not darken, as in the SVG's group.
            cairo_push_group(cr);
            cairo_set_source_rgb(cr, m_lines.ink[0], m_lines.ink[1],
                                 m_lines.ink[2]);
            for (const VectorLines::Path& path : group.paths) {
                for (const std::vector<float>& polygon : path.polygons) {
                    for (size_t i = 0; i + 1 < polygon.size(); i += 2)
                        (i == 0 ? cairo_move_to : cairo_line_to)(
                            cr, polygon[i], polygon[i + 1]);
                    cairo_close_path(cr);
                }
                cairo_fill(cr);
            }
            cairo_pop_group_to_source(cr);
            cairo_paint_with_alpha(cr, m_lines.opacity);
        }
        cairo_show_page(cr);
        const cairo_status_t drawn = cairo_status(cr);
        cairo_destroy(cr);
        cairo_surface_finish(pdf);
        const cairo_status_t written = cairo_surface_status(pdf);
        cairo_surface_destroy(pdf);
        if (!m_write_error.empty())
            throw std::runtime_error(m_write_error);
        check(drawn, "the page");
        check(written, "the file");
    }

private:
    static cairo_status_t on_write(void* closure, const unsigned char* data,
                                   unsigned int length)
    {
        auto* self = static_cast<PdfOutput*>(closure);
        try {
            self->m_image.file->write(data, length);
            return CAIRO_STATUS_SUCCESS;
        } catch (const std::exception& e) {
            if (self->m_write_error.empty())
                self->m_write_error = e.what();
            return CAIRO_STATUS_WRITE_ERROR;
        }
    }

    static void check(cairo_status_t status, const char* what)
    {
        if (status != CAIRO_STATUS_SUCCESS)
            throw std::runtime_error(std::string("cairo could not make ") +
                                     what + ": " +
                                     cairo_status_to_string(status));
    }

    DisplayImage m_image;
    cairo_surface_t* m_fills = nullptr;
    VectorLines m_lines;
    std::string m_write_error;
};

} // namespace

} // namespace comicpass

COMICPASS_DISPLAY_MODULE(comicpass::PdfOutput)
