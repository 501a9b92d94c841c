// comicpass: write the comic frame to EXR, PNG, JPEG or TIFF, atomically.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <comicpass/color.h>
#include <comicpass/options.h>

#include "canvas/canvas.h"
#include "exr/part_header.h"
#include "strokes/strokes.h"

namespace comicpass {

/// A finished image written as a part after the frame's: another view's
/// comic frame, or a kept input part over other pixels.
struct ExtraPart {
    PartHeader header; ///< windows, channels, name, view, attributes
    /// Rows [y0, y1), every channel in its native format, interleaved.
    std::function<std::vector<unsigned char>(int y0, int y1)> rows;
};

struct VectorLines;

/// What a vector output (SVG, PDF) draws its lines with: the strokes
/// chained from the outline's edges (Canvas::collect_edges), in the ink.
struct VectorSource {
    StrokeParams strokes{};
    glm::vec3 ink{0.0f}; ///< in the working space
    float opacity = 1;
    /// No pass but the outline paints: the file holds the lines alone.
    bool lines_only = false;
    /// The name of an object by its ID (its Cryptomatte name, where it has
    /// one).
    std::function<std::string(float)> object_name;
    /// What is done to the chained strokes before they are drawn (the
    /// brush's widths with outline.style=strokes); may be empty.
    std::function<void(std::vector<Stroke>&)> shape_strokes;
};

/// Whether `format` (output_format_for()) draws lines as vectors.
inline bool is_vector_format(const std::string& format)
{
    return format == "svg" || format == "pdf";
}

/// The vector image's lines: the strokes of `crossings` (a frame's, in
/// row order, over data window `dw`), in the display window `full`'s
/// coordinates, grouped by object in the order they first appear.
VectorLines vector_lines(const std::vector<EdgeCrossing>& crossings,
                         const Region& dw, const Region& full,
                         const VectorSource& source,
                         const ColorManagement& color);

/// The file format for `path` ("openexr", "png", "jpeg", "tiff", "svg",
/// "pdf"); throws a usage Error for anything else.
std::string output_format_for(const std::string& path);

/// Throw a usage Error when `options` ask for what only an EXR output at
/// `path` can hold (the input's layers, masks).
void check_output_options(const std::string& path,
                          const OutputOptions& options);

/// What the writer takes from the input, read from its headers: its
/// metadata, the date that makes the output reproducible, and its parts
/// with their channels' full names (for --keep-layers).
struct InputHeader {
    Metadata metadata;    ///< the first part's attributes
    std::string datetime; ///< "YYYY:MM:DD hh:mm:ss"
    struct Part {
        PartHeader header;
        std::vector<std::string>
            channel_names; ///< with the part's layer prefix
    };
    std::vector<Part> parts;
};

/// Rows [y0, y1) of one input part, every channel in its native format,
/// interleaved: what --keep-layers copies through.
using NativeRows =
    std::function<std::vector<unsigned char>(int part, int y0, int y1)>;

/// Where a frame's finished strips go, in row order: a file (FrameWriter)
/// or memory (MemoryImage).
class StripSink {
public:
    virtual ~StripSink() = default;
    /// Take the rows `frame` holds, which follow the rows taken so far;
    /// the strip may be consumed.
    virtual void write(Canvas& frame) = 0;
    /// Every row has been taken.
    virtual void finish() = 0;
};

/// The frame's premultiplied RGBA in the EXR output's colour space, kept
/// in memory as floats: the pixels an EXR of the same frame holds. Each
/// strip is copied, not consumed.
class MemoryImage : public StripSink {
public:
    MemoryImage(const ColorManagement& color, const Region& data_window,
                int threads, std::vector<float>& rgba);
    void write(Canvas& frame) override;
    void finish() override {}

private:
    const ColorManagement& m_color;
    Region m_dw;
    int m_threads;
    std::vector<float>& m_rgba;
};

/// Writes a frame strip by strip, in row order, so a streamed frame is
/// never whole in memory. Files are written to a hidden temporary name in
/// the same folder and renamed into place by finish(), so the output path
/// never holds a partial file; a writer destroyed before finish() removes
/// its temporary file. `input` and `kept_rows` supply the layers and
/// metadata for keep_layers (`kept_rows` may be empty otherwise); `color`
/// converts the working-space frame to the EXR output
/// space, or through the display/view transform for 8- and 16-bit formats,
/// in place: each strip written is consumed. `view_parts` (EXR) are the
/// other views' frames, written as parts after the frame's.
class FrameWriter : public StripSink {
public:
    FrameWriter(const InputHeader& input, NativeRows kept_rows,
                const OutputOptions& options, const ColorManagement& color,
                const Region& data_window, const Region& display_window,
                const std::vector<std::string>& mask_names,
                const std::vector<ExtraPart>& view_parts = {},
                const VectorSource* vector = nullptr);
    ~FrameWriter() override;
    FrameWriter(const FrameWriter&) = delete;
    FrameWriter& operator=(const FrameWriter&) = delete;

    /// Pixels [x0, x1) of display row y outside the data window, as
    /// premultiplied working-space RGBA; display formats only.
    using OutsideFill = std::function<void(int y, int x0, int x1, float* rgba)>;
    /// What display images show outside the data window (by default
    /// transparent black).
    void set_outside_fill(OutsideFill fill);

    /// Write the rows `frame` holds, which follow the rows written so far.
    void write(Canvas& frame) override;
    /// Close the file and move it into place.
    void finish() override;
    /// For options.path "-": the complete EXR, after finish().
    std::vector<unsigned char>& bytes();

private:
    class Impl;
    std::unique_ptr<Impl> m_impl;
};

} // namespace comicpass
