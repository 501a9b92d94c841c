// comicpass: write the comic frame, atomically.
#include "output/frame_writer.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <set>
#include <unistd.h>

#include <Imath/half.h>
#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <fmt/format.h>

#include <comicpass/error.h>

#include "output/display_output.h"
#include "output/exr_header_out.h"
#include "output/output_file.h"
#include "output/samples.h"
#include "output/temp_files.h"
#include "util/parallel.h"
#include "util/pixel_memory.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;

std::string output_format_for(const std::string& path)
{
    if (path == "-")
        return "openexr";
    std::string ext = std::filesystem::path(path).extension().string();
    ext = text::lower(ext.empty() ? ext : ext.substr(1));
    if (ext == "exr")
        return "openexr";
    if (ext == "png")
        return "png";
    if (ext == "jpg" || ext == "jpeg")
        return "jpeg";
    if (ext == "tif" || ext == "tiff")
        return "tiff";
    if (ext == "svg" || ext == "pdf")
        return ext;
    fail_setting(ErrorKind::Usage, {"output", path},
                 "unsupported output extension '{}'; expected .exr, .png, "
                 ".jpg, .tif, .svg or .pdf",
                 ext.empty() ? "(none)" : "." + ext);
}

void check_output_options(const std::string& path, const OutputOptions& options)
{
    const std::string format_name = output_format_for(path);
    if ((options.keep_layers || options.masks) && format_name != "openexr")
        fail_setting(
            ErrorKind::Usage, {"output", path},
            "keeping the input's layers and adding masks need an EXR output; "
            "found a {} file name",
            format_name);
    if (options.display_bits != 0 && options.display_bits != 8 &&
        options.display_bits != 16)
        fail_setting(ErrorKind::Usage,
                     {"bits", std::to_string(options.display_bits)},
                     "expected 8 or 16 bits per sample");
    if (options.display_bits == 16 &&
        (format_name == "jpeg" || is_vector_format(format_name)))
        fail_setting(ErrorKind::Usage, {"output", path},
                     "{} holds 8 bits per sample; found --bits 16 (write "
                     ".png or .tif for 16 bits)",
                     text::upper(format_name));
    if (options.jpeg_quality < 1 || options.jpeg_quality > 100)
        fail_setting(ErrorKind::Usage,
                     {"quality", std::to_string(options.jpeg_quality)},
                     "expected a JPEG quality from 1 to 100");
    std::error_code ec;
    if (path != "-" && std::filesystem::is_directory(path, ec))
        fail_setting(ErrorKind::Usage, {"output", path},
                     "is a folder; expected the name of a file to write");
    // Before any frame is rendered, not when the first is written.
    if (format_name == "openexr")
        check_compression(options.compression);
}

// The writer's state: the output's parts (or display image), the file (or
// bytes for stdout) and the rows written so far.
class FrameWriter::Impl {
public:
    Impl(const InputHeader& input, NativeRows kept_rows,
         const OutputOptions& options, const ColorManagement& color,
         const Region& data_window, const Region& display_window,
         const std::vector<std::string>& mask_names,
         const std::vector<ExtraPart>& view_parts, const VectorSource* vector);
    ~Impl();

    void write(Canvas& frame);
    void finish();

    std::vector<unsigned char> m_bytes; ///< the EXR, for stdout
    FrameWriter::OutsideFill m_outside;

private:
    void open_exr(const InputHeader& input,
                  const std::vector<std::string>& mask_names);
    void write_exr(Canvas& frame);
    void write_display(Canvas& frame, int until);
    // m_outside's pixels of display rows [b0, b1) in m_display.
    void fill_outside(int b0, int b1);
    void write_separate_parts();
    [[noreturn]] void failed(const std::string& why);
    void discard();

    NativeRows m_kept_rows;
    size_t m_parts = 0;
    OutputOptions m_options;
    size_t m_view_parts = 0; // the last parts: other views' frames
    const ColorManagement& m_color;
    std::string m_format;
    Region m_dw, m_full;
    std::vector<KeptChannel> m_kept;
    std::vector<PartHeader::Channel> m_channels; // the frame part's
    /// Parts written after the frame's.
    std::vector<ExtraPart> m_separate;
    std::string m_shown_name, m_final, m_temp;
    std::unique_ptr<TempFileRegistration> m_registration;
    std::unique_ptr<OutputFile> m_file;
    /// The EXR's, over m_file or m_bytes.
    std::unique_ptr<Imf::OStream> m_stream;
    std::unique_ptr<Imf::MultiPartOutputFile> m_exr;
    std::unique_ptr<DisplayOutput> m_display_out;
    /// SVG and PDF: what the lines are drawn with, and the frame's edges.
    std::optional<VectorSource> m_vector;
    std::vector<EdgeCrossing> m_crossings;
    int m_display_bits = 8, m_display_channels = 4;
    int m_next_row = 0;
    bool m_finished = false;
    // In plane memory: a block is up to 64 rows of the frame, fresh pages
    // to fault in from malloc.
    ScratchVector<unsigned char> m_native; // one block in the file's formats
    ScratchVector<float> m_display;        // one block of display RGBA
};

FrameWriter::Impl::Impl(const InputHeader& input, NativeRows kept_rows,
                        const OutputOptions& options,
                        const ColorManagement& color, const Region& data_window,
                        const Region& display_window,
                        const std::vector<std::string>& mask_names,
                        const std::vector<ExtraPart>& view_parts,
                        const VectorSource* vector)
    : m_kept_rows(std::move(kept_rows)), m_parts(input.parts.size()),
      m_options(options), m_view_parts(view_parts.size()), m_color(color),
      m_format((check_output_options(options.path, options),
                output_format_for(options.path))),
      m_dw(data_window), m_full(display_window),
      m_separate(separate_parts(input, m_kept_rows, options, m_dw, view_parts))
{
    if (vector && is_vector_format(m_format))
        m_vector = *vector;
    m_next_row = m_format == "openexr" ? m_dw.ybegin : m_full.ybegin;
    if (options.path == "-") {
        m_shown_name = "<stdout>";
        m_stream = std::make_unique<MemoryOutput>(m_bytes);
    } else {
        m_shown_name =
            options.shown_name.empty() ? options.path : options.shown_name;
        m_final = final_path(options.path);
        remove_stale_temp_files(folder_of(m_final));
        // Hidden, so a half-written file is never mistaken for a frame.
        m_temp = temp_path_for(m_final);
        m_registration = std::make_unique<TempFileRegistration>(m_temp);
        try {
            m_file = std::make_unique<OutputFile>(m_temp);
        } catch (const std::exception& e) {
            discard();
            fail(ErrorKind::Output, "{}: cannot create a file in {}: {}",
                 m_shown_name, folder_of(m_final), e.what());
        }
        m_stream = std::make_unique<ExrFileOutput>(*m_file, m_shown_name);
    }
    try {
        if (m_format == "openexr") {
            open_exr(input, mask_names);
        } else {
            DisplayImage image;
            image.file = m_file.get();
            image.format = m_format;
            image.width = m_full.width();
            image.height = m_full.height();
            image.channels = m_display_channels = m_format == "jpeg" ? 3 : 4;
            image.bits = m_display_bits = options.display_bits
                                              ? options.display_bits
                                          : m_format == "tiff" ? 16
                                                               : 8;
            image.lines_only = m_vector && m_vector->lines_only;
            image.quality = options.jpeg_quality;
            image.pixel_aspect = input.metadata.exr().pixelAspectRatio();
            image.colorspace = color.display_colorspace();
            image.software = "comicpass " COMICPASS_VERSION;
            image.datetime = input.datetime;
            m_display_out = open_display_output(image);
        }
    } catch (const Error&) {
        discard();
        throw;
    } catch (const std::exception& e) {
        failed(e.what());
    }
}

void FrameWriter::Impl::open_exr(const InputHeader& input,
                                 const std::vector<std::string>& mask_names)
{
    std::vector<Imf::Header> headers = {frame_header(input, m_options, m_color,
                                                     m_dw, m_full, mask_names,
                                                     m_kept, m_channels)};
    if (!m_options.view.empty())
        headers[0].setView(m_options.view);
    for (const ExtraPart& part : m_separate)
        headers.push_back(separate_header(part.header, m_options.compression));
    if (!m_separate.empty()) {
        // A multi-part file: every part needs a name, and a unique one.
        std::string name = m_options.view.empty() ? "rgba" : m_options.view;
        for (const ExtraPart& part : m_separate)
            if (part.header.name == name)
                name = "comicpass";
        headers[0].setName(name);
        // The frame's and the other views' parts keep their names; a kept
        // input part that has one of them (a part-per-view input keeps
        // its "right" beside the right view's frame) becomes
        // "<name>_input".
        const size_t views_from = headers.size() - m_view_parts;
        std::set<std::string> taken = {name};
        for (size_t i = views_from; i < headers.size(); ++i)
            taken.insert(headers[i].name());
        for (size_t i = 1; i < views_from; ++i) {
            const std::string own = headers[i].name();
            std::string unique = own;
            for (int n = 1; taken.count(unique); ++n)
                unique = own + "_input" + (n > 1 ? std::to_string(n) : "");
            headers[i].setName(unique);
            taken.insert(unique);
        }
    }
    const int threads =
        m_options.threads > 0 ? m_options.threads : thread_limit();
    // The command line has sized it already; a Python render has not.
    size_exr_pool(threads);
    m_exr = std::make_unique<Imf::MultiPartOutputFile>(
        *m_stream, headers.data(), int(headers.size()), false, threads);
}

FrameWriter::Impl::~Impl()
{
    if (!m_finished)
        discard();
}

void FrameWriter::Impl::failed(const std::string& why)
{
    discard();
    fail(ErrorKind::Output, "{}: could not write the image: {}", m_shown_name,
         why);
}

void FrameWriter::Impl::discard()
{
    // Closing an unfinished EXR part throws nothing but leaves a file with
    // a partial chunk table, which is removed here.
    try {
        m_exr.reset();
        m_display_out.reset();
    } catch (...) {
    }
    m_file.reset();
    if (!m_temp.empty())
        ::unlink(m_temp.c_str());
    m_registration.reset();
}

void FrameWriter::Impl::write(Canvas& frame)
{
    if (m_format == "openexr")
        write_exr(frame);
    else
        write_display(frame, frame.rows_end());
    if (const LineEdges* edges = frame.edges(); edges && m_vector)
        for (int y = edges->rows_begin(); y < edges->rows_end(); ++y)
            m_crossings.insert(m_crossings.end(), edges->row(y).begin(),
                               edges->row(y).end());
}

void FrameWriter::Impl::write_exr(Canvas& frame)
{
    const int y0 = frame.rows_begin(), y1 = frame.rows_end();
    const int width = m_dw.width();
    // In place: the strip is finished, and a copy would cost its size again.
    m_color.working_to_output(frame.rgba_pixels().data(), width, y1 - y0,
                              m_options.threads);
    size_t pixel_bytes = 0;
    for (const PartHeader::Channel& c : m_channels)
        pixel_bytes += sample_bytes(c.type);
    // Kept layers: the same rows of each input part, in native formats.
    std::vector<std::vector<unsigned char>> part_rows(m_parts);
    for (const KeptChannel& k : m_kept)
        if (part_rows[size_t(k.subimage)].empty())
            part_rows[size_t(k.subimage)] = m_kept_rows(k.subimage, y0, y1);
    const int nmasks = m_options.masks ? int(frame.mask_names().size()) : 0;
    const size_t rgba_bytes = sample_bytes(m_options.data_type);
    // Packed in blocks, so the native copy stays small whatever the strip.
    const int block = 64;
    for (int b0 = y0; b0 < y1; b0 += block) {
        const int b1 = std::min(b0 + block, y1);
        const size_t n = size_t(b1 - b0) * size_t(width);
        m_native.resize(pixel_bytes * n);
        const float* rgba = frame.rgba(m_dw.xbegin, b0);
        for (size_t i = 0; i < n; ++i) {
            unsigned char* dst = m_native.data() + i * pixel_bytes;
            size_t off = 0;
            for (int c = 0; c < 4; ++c) {
                put_sample(dst + off, m_options.data_type,
                           rgba[i * 4 + size_t(c)]);
                off += rgba_bytes;
            }
            for (int m = 0; m < nmasks; ++m) {
                put_sample(dst + off, SampleType::Float,
                           frame.mask(m, m_dw.xbegin, b0)[i]);
                off += sizeof(float);
            }
            const size_t row_in_strip = size_t(b0 - y0) * size_t(width) + i;
            for (const KeptChannel& k : m_kept) {
                put_kept(dst + off,
                         part_rows[size_t(k.subimage)].data() +
                             row_in_strip * k.stride + k.offset,
                         k.format);
                off += sample_bytes(k.format);
            }
        }
        try {
            Imf::OutputPart part(*m_exr, 0);
            part.setFrameBuffer(interleaved(m_channels, m_native.data(),
                                            m_dw.xbegin, b0, width));
            part.writePixels(b1 - b0);
        } catch (const std::exception& e) {
            failed(e.what());
        }
        m_next_row = b1;
    }
}

void FrameWriter::Impl::fill_outside(int b0, int b1)
{
    const int width = m_full.width();
    for (int y = b0; y < b1; ++y) {
        float* row = m_display.data() + 4 * size_t(y - b0) * size_t(width);
        auto fill = [&](int x0, int x1) {
            if (x0 < x1)
                m_outside(y, x0, x1, row + 4 * size_t(x0 - m_full.xbegin));
        };
        if (y < m_dw.ybegin || y >= m_dw.yend) {
            fill(m_full.xbegin, m_full.xend);
            continue;
        }
        fill(m_full.xbegin, std::min(m_full.xend, m_dw.xbegin));
        fill(std::max(m_full.xbegin, m_dw.xend), m_full.xend);
    }
}

void FrameWriter::Impl::write_display(Canvas& frame, int until)
{
    // Display-referred: the display window, through the display/view
    // transform, with unassociated alpha as PNG/TIFF readers expect;
    // transparent black outside the data window. Rows are emitted in
    // display order up to `until`.
    const int width = m_full.width(), nch = m_display_channels;
    const bool has_alpha = nch == 4;
    const size_t sample = size_t(m_display_bits / 8);
    const size_t pixel_bytes = sample * size_t(nch);
    const int block = 64;
    until = std::min(until, m_full.yend);
    while (m_next_row < until) {
        const int b0 = m_next_row, b1 = std::min(b0 + block, until);
        const size_t n = size_t(b1 - b0) * size_t(width);
        m_display.assign(n * 4, 0.0f);
        if (m_outside)
            fill_outside(b0, b1);
        for (int y = std::max(b0, m_dw.ybegin); y < std::min(b1, m_dw.yend);
             ++y) {
            if (y < frame.rows_begin() || y >= frame.rows_end())
                continue;
            for (int x = std::max(m_full.xbegin, m_dw.xbegin);
                 x < std::min(m_full.xend, m_dw.xend); ++x) {
                const float* p = frame.rgba(x, y);
                const float a = std::clamp(p[3], 0.0f, 1.0f);
                // JPEG has no alpha: keep the premultiplied colour (over
                // black).
                const float inv = (has_alpha && a > 0.0f) ? 1.0f / a : 1.0f;
                float* d =
                    m_display.data() + 4 * (size_t(y - b0) * size_t(width) +
                                            size_t(x - m_full.xbegin));
                d[0] = p[0] * inv;
                d[1] = p[1] * inv;
                d[2] = p[2] * inv;
                d[3] = a;
            }
        }
        m_color.working_to_display(m_display.data(), width, b1 - b0,
                                   m_options.threads);
        m_native.resize(pixel_bytes * n);
        for (size_t i = 0; i < n; ++i) {
            unsigned char* dst = m_native.data() + i * pixel_bytes;
            for (int c = 0; c < nch; ++c)
                put_display(dst + size_t(c) * sample, m_display_bits,
                            m_display[4 * i + size_t(c)]);
        }
        try {
            m_display_out->write_rows(b0 - m_full.ybegin, b1 - m_full.ybegin,
                                      m_native.data());
        } catch (const std::exception& e) {
            failed(e.what());
        }
        m_next_row = b1;
    }
}

void FrameWriter::Impl::write_separate_parts()
{
    for (size_t p = 0; p < m_separate.size(); ++p) {
        const ExtraPart& part = m_separate[p];
        const PartHeader& header = part.header;
        const size_t pixel_bytes = header.pixel_bytes();
        const size_t width = size_t(header.width());
        const Region& dw = header.data_window;
        for (int y0 = dw.ybegin; y0 < dw.yend; y0 += 64) {
            const int y1 = std::min(y0 + 64, dw.yend);
            std::vector<unsigned char> rows = part.rows(y0, y1);
            // Finite, as every output sample is; the rest bit for bit.
            const size_t n = size_t(y1 - y0) * width;
            size_t offset = 0;
            for (const PartHeader::Channel& c : header.channels) {
                for (size_t i = 0; i < n; ++i) {
                    unsigned char* sample =
                        rows.data() + i * pixel_bytes + offset;
                    put_kept(sample, sample, c.type);
                }
                offset += sample_bytes(c.type);
            }
            try {
                Imf::OutputPart out(*m_exr, int(p) + 1);
                out.setFrameBuffer(interleaved(header.channels, rows.data(),
                                               dw.xbegin, y0, int(width)));
                out.writePixels(y1 - y0);
            } catch (const std::exception& e) {
                failed(e.what());
            }
        }
    }
}

void FrameWriter::Impl::finish()
{
    try {
        if (m_format != "openexr") {
            Canvas none;
            write_display(none, m_full.yend);
            if (m_vector)
                m_display_out->set_lines(vector_lines(m_crossings, m_dw, m_full,
                                                      *m_vector, m_color));
            m_display_out->close();
            m_display_out.reset();
        } else {
            write_separate_parts();
            // Writes the chunk tables, and swallows a failure to: the file
            // keeps it for finish().
            m_exr.reset();
        }
        if (m_file)
            m_file->finish(m_options.sync);
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        failed(e.what());
    }
    if (m_temp.empty()) {
        m_finished = true;
        return;
    }
    keep_mode_of(m_final, m_temp);
    if (std::rename(m_temp.c_str(), m_final.c_str()) != 0) {
        int err = errno;
        discard();
        fail(ErrorKind::Output,
             "{}: the finished file could not replace {}: {}", m_shown_name,
             m_final, std::strerror(err));
    }
    m_registration.reset();
    if (m_options.sync)
        sync_folder(folder_of(m_final));
    m_finished = true;
}

FrameWriter::FrameWriter(const InputHeader& input, NativeRows kept_rows,
                         const OutputOptions& options,
                         const ColorManagement& color,
                         const Region& data_window,
                         const Region& display_window,
                         const std::vector<std::string>& mask_names,
                         const std::vector<ExtraPart>& view_parts,
                         const VectorSource* vector)
    : m_impl(std::make_unique<Impl>(input, std::move(kept_rows), options, color,
                                    data_window, display_window, mask_names,
                                    view_parts, vector))
{
}

FrameWriter::~FrameWriter() = default;

void FrameWriter::write(Canvas& frame) { m_impl->write(frame); }

MemoryImage::MemoryImage(const ColorManagement& color,
                         const Region& data_window, int threads,
                         std::vector<float>& rgba)
    : m_color(color), m_dw(data_window), m_threads(threads), m_rgba(rgba)
{
    m_rgba.assign(size_t(m_dw.width()) * size_t(m_dw.height()) * 4, 0.0f);
}

void MemoryImage::write(Canvas& frame)
{
    const int y0 = frame.rows_begin(), y1 = frame.rows_end();
    const int width = m_dw.width();
    // A copy, converted: the strip stays as it was, for a file's writer.
    const float* rgba = frame.rgba(m_dw.xbegin, y0);
    float* rows = m_rgba.data() + size_t(y0 - m_dw.ybegin) * size_t(width) * 4;
    std::copy(rgba, rgba + size_t(width) * size_t(y1 - y0) * 4, rows);
    m_color.working_to_output(rows, width, y1 - y0, m_threads);
}

void FrameWriter::set_outside_fill(OutsideFill fill)
{
    m_impl->m_outside = std::move(fill);
}

void FrameWriter::finish() { m_impl->finish(); }

std::vector<unsigned char>& FrameWriter::bytes() { return m_impl->m_bytes; }

} // namespace comicpass
