// comicpass: rows of a part decoded through OpenEXR's Core C API
// (internal): the chunks side by side on the thread pool, only the channels
// asked for, straight from each chunk's decompressed lines.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <libdeflate.h>
#include <openexr.h>

#include "exr/core_file.h"
#include "exr/part_header.h"
#include "util/pixel_memory.h"

namespace comicpass {

struct FreeInflater {
    void operator()(libdeflate_decompressor* d) const
    {
        libdeflate_free_decompressor(d);
    }
};

// Rows of one part's channels [chbegin, chend) through OpenEXR's Core C
// API, pixel-interleaved (native formats, or all as `as`): the chunks that
// hold the rows decoded side by side on the thread pool, only those
// channels unpacked, decode pipelines (and their megabyte buffers) kept
// from chunk to chunk.
class CoreRows {
public:
    CoreRows(const CoreFile& core, const PartHeader& header, int part,
             int chbegin, int chend, std::optional<SampleType> as);
    CoreRows(const CoreRows&) = delete;
    CoreRows& operator=(const CoreRows&) = delete;
    ~CoreRows();

    /// Core reads every channel asked for.
    bool usable() const { return !m_channel.empty(); }
    size_t pixel_bytes() const { return m_pixel_bytes; }
    /// read_lines() can be used.
    bool lines() const { return m_lines; }
    int lines_per_chunk() const { return m_lines_per_chunk; }

    /// Called with each line y of a chunk, the first pixel x0 and the
    /// number of pixels n it holds of the row (the whole row for scanlines,
    /// a tile's width for tiles) and, for each channel of the range, where
    /// its values of that line start (native values, one after another);
    /// lines of several chunks at once, from the thread pool.
    using LineSink =
        std::function<void(int y, int x0, int n, const unsigned char* const*)>;

    /// Rows [y0, y1) handed to `sink` straight from each chunk's (scanline
    /// block's or tile's) decompressed bytes, without unpacking them into
    /// pixels first; false with `error` set when a chunk cannot be read.
    /// Only the channels of the range `wanted` (indices into it) are given:
    /// the others' pointers are null, and a ZIP chunk's filter is undone
    /// for the wanted ones alone.
    bool read_lines(int y0, int y1, const std::vector<int>& wanted,
                    const LineSink& sink, std::string& error) const;

    /// Rows [y0, y1), the part's whole width, into `out`; false with
    /// `error` set when a chunk cannot be read or decoded.
    bool read(int y0, int y1, unsigned char* out, std::string& error) const;

private:
    /// A chunk, and where its first pixel is (Core gives a tile's indices).
    struct Piece {
        exr_chunk_info_t info;
        int x0, y0;
    };

    /// The chunks that hold rows [y0, y1): scanline blocks, or every tile
    /// of the tile rows (level 0).
    bool pieces(int y0, int y1, std::vector<Piece>& out,
                std::string& error) const;

    /// The chunk's pixels lie within the part's rows (a scanline block is
    /// the whole width).
    bool fits(const Piece& p) const;

    struct Pipeline {
        exr_decode_pipeline_t decode{}; // EXR_DECODE_PIPELINE_INITIALIZER
        bool initialized = false;
        // ZIP chunks: inflated here, then unfiltered into Core's buffer.
        std::unique_ptr<libdeflate_decompressor, FreeInflater> inflater;
        std::vector<uint8_t, UninitialisedAllocator<uint8_t>> inflated;
        // For read_lines(): a ZIP chunk is only inflated into Core's
        // buffer, and its filter undone for the wanted channels as they
        // are read (filtered: this chunk was).
        bool leave_filtered = false, filtered = false;
    };

    // OpenEXR's ZIP and ZIPS decompression, done by libdeflate and a
    // 16-bytes-at-a-time unfilter (exr/zip.cpp) instead of Core 3.1's
    // byte loops: the same bytes.
    static exr_result_t decompress_zip(exr_decode_pipeline_t* decode);

    Pipeline* take_pipeline() const;

    void give_back(Pipeline* p) const;

    /// Channels as (Core index, index in the range), in line order.
    using ChannelOrder = std::vector<std::pair<int, int>>;
    exr_result_t sink_chunk_lines(const exr_decode_pipeline_t& decode,
                                  const Piece& piece, int y0, int y1,
                                  const ChannelOrder& in_line,
                                  const LineSink& sink) const;
    exr_result_t sink_filtered_lines(const exr_decode_pipeline_t& decode,
                                     const Piece& piece, int first, int end,
                                     const ChannelOrder& in_line,
                                     const std::vector<size_t>& at,
                                     size_t line_bytes,
                                     const LineSink& sink) const;

    using ChunkVisitor =
        std::function<exr_result_t(const exr_decode_pipeline_t&)>;

    // One chunk's channels into `base` (`line` bytes a row); or, with
    // `visit`, only decompressed, and handed to it before the pipeline's
    // buffers are reused.
    exr_result_t decode_chunk(const exr_chunk_info_t& info, unsigned char* base,
                              size_t line,
                              const ChunkVisitor* visit = nullptr) const;

    exr_const_context_t m_context;
    const PartHeader& m_header;
    int m_part;
    std::vector<int> m_channel;   // Core index per channel of the range
    std::vector<size_t> m_offset; // per channel, in an output pixel
    size_t m_pixel_bytes = 0;
    bool m_as_float = false;
    bool m_zip = false;   // ZIP or ZIPS: decompress_zip()
    bool m_lines = false; // read_lines() can be used
    int m_lines_per_chunk = 1;
    mutable std::mutex m_pipelines_mutex;
    mutable std::vector<std::unique_ptr<Pipeline>> m_pipelines;
    mutable std::vector<Pipeline*> m_free_pipelines;
};

} // namespace comicpass
