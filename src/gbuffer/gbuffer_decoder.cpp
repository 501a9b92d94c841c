// comicpass: decode the roles a plan asks for, whole or rows at a time,
// each stored as the plan asks.
#include "gbuffer/gbuffer_file.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <tuple>

#include <Imath/half.h>
#include <libdeflate.h>

#include <comicpass/error.h>

#include "exr/core_file.h"
#include "exr/sample_unpack.h"
#include "exr/zip.h"
#include "util/parallel.h"

namespace comicpass {

namespace {

// OpenEXR Core's buffers for a chunk (packed, unpacked, scratch: megabytes
// each for a wide G-buffer, a few pipelines a frame) in pixel memory, so on
// huge pages: as 4 KB pages they were most of a frame's page faults. One
// of 128 KB up (which malloc maps afresh, page by page, each time) gets a
// whole huge page too: a packed ZIP chunk of a half G-buffer is ~360 KB,
// and a new one was asked for whenever a chunk was larger than the
// pipeline's last (1,075 of a 1080p run's 3,375 faults, all in the
// decode). Smaller ones stay malloc's, reused from its heap: a small
// frame's buffers would otherwise cost it megabytes.
void* core_buffer_alloc(exr_transcoding_pipeline_buffer_id_t, size_t bytes)
{
    constexpr size_t mapped_by_malloc = size_t(128) << 10, huge_page = size_t(2)
                                                                       << 20;
    try {
        return allocate_pixel_memory(
            bytes >= mapped_by_malloc ? std::max(bytes, huge_page) : bytes);
    } catch (const std::bad_alloc&) {
        return nullptr; // Core reports EXR_ERR_OUT_OF_MEMORY
    }
}

void core_buffer_free(exr_transcoding_pipeline_buffer_id_t, void* memory)
{
    free_pixel_memory(memory);
}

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
             int chbegin, int chend, std::optional<SampleType> as)
        : m_context(core.context()), m_header(header), m_part(part)
    {
        for (int c = chbegin; c < chend; ++c) {
            m_offset.push_back(m_pixel_bytes);
            m_pixel_bytes +=
                sample_bytes(as ? *as : header.channels[size_t(c)].type);
        }
        m_as_float = as == SampleType::Float;
        exr_compression_t compression = EXR_COMPRESSION_NONE;
        m_zip = exr_get_compression(m_context, part, &compression) ==
                    EXR_ERR_SUCCESS &&
                (compression == EXR_COMPRESSION_ZIP ||
                 compression == EXR_COMPRESSION_ZIPS);
        // Each channel's Core index, by name; every one must be there, at
        // full resolution.
        const exr_attr_chlist_t* list = nullptr;
        if (chend <= chbegin ||
            exr_get_channels(m_context, part, &list) != EXR_ERR_SUCCESS ||
            !list)
            return;
        // OpenEXR Core 3.1 cannot decode DWAA and DWAB ("not yet
        // implemented"), and decodes B44 and B44A parts' float and uint
        // channels wrongly; OpenEXR's C++ library gets them right, so such
        // parts go through it.
        if (compression == EXR_COMPRESSION_DWAA ||
            compression == EXR_COMPRESSION_DWAB)
            return;
        if (compression == EXR_COMPRESSION_B44 ||
            compression == EXR_COMPRESSION_B44A)
            for (int k = 0; k < list->num_channels; ++k)
                if (list->entries[k].pixel_type != EXR_PIXEL_HALF)
                    return;
        std::vector<int> index(size_t(chend - chbegin), -1);
        for (int c = chbegin; c < chend; ++c) {
            const std::string& name = header.channels[size_t(c)].name;
            for (int k = 0; k < list->num_channels; ++k) {
                const exr_attr_chlist_entry_t& e = list->entries[k];
                if (name == std::string(e.name.str, size_t(e.name.length)) &&
                    e.x_sampling == 1 && e.y_sampling == 1)
                    index[size_t(c - chbegin)] = k;
            }
            if (index[size_t(c - chbegin)] < 0)
                return;
        }
        m_channel = std::move(index);
        // Lines straight from Core's decompressed chunk need every channel
        // of the part at full resolution (a subsampled one changes the
        // layout of alternate lines), scanlines, and little-endian bytes.
        bool full_resolution = true;
        for (int k = 0; k < list->num_channels; ++k)
            full_resolution &= list->entries[k].x_sampling == 1 &&
                               list->entries[k].y_sampling == 1;
        int32_t lines = 1;
        if (header.tile_width > 0)
            m_lines_per_chunk = std::max(1, header.tile_height);
        else if (exr_get_scanlines_per_chunk(m_context, m_part, &lines) ==
                 EXR_ERR_SUCCESS)
            m_lines_per_chunk = std::max(1, int(lines));
        m_lines = full_resolution && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
    }
    CoreRows(const CoreRows&) = delete;
    CoreRows& operator=(const CoreRows&) = delete;
    ~CoreRows()
    {
        for (const std::unique_ptr<Pipeline>& p : m_pipelines)
            if (p->initialized)
                exr_decoding_destroy(m_context, &p->decode);
    }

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
                    const LineSink& sink, std::string& error) const
    {
        // The wanted channels in the order of their bytes in a line.
        std::vector<std::pair<int, int>> in_line; // (Core index, range index)
        for (int c : wanted)
            in_line.emplace_back(m_channel[size_t(c)], c);
        std::sort(in_line.begin(), in_line.end());
        std::vector<Piece> chunks;
        if (!pieces(y0, y1, chunks, error))
            return false;
        std::atomic<exr_result_t> failed{EXR_ERR_SUCCESS};
        const size_t nch = m_channel.size();
        parallel_for(int64_t(0), int64_t(chunks.size()), [&](int64_t i) {
            const exr_chunk_info_t& info = chunks[size_t(i)].info;
            const int x0 = chunks[size_t(i)].x0, start_y = chunks[size_t(i)].y0;
            if (!fits(chunks[size_t(i)]))
                return failed.store(EXR_ERR_CORRUPT_CHUNK);
            const ChunkVisitor visit =
                [&](const exr_decode_pipeline_t& decode) {
                    // A line holds each channel's values in turn.
                    std::vector<size_t> at(size_t(decode.channel_count));
                    size_t line_bytes = 0;
                    for (int k = 0; k < decode.channel_count; ++k) {
                        at[size_t(k)] = line_bytes;
                        line_bytes +=
                            size_t(decode.channels[k].width) *
                            size_t(decode.channels[k].bytes_per_element);
                    }
                    // Never past what Core decompressed (its size is
                    // the header's, and Core checks the chunk fills it).
                    if (!decode.unpacked_buffer ||
                        line_bytes * size_t(info.height) >
                            decode.chunk.unpacked_size)
                        return EXR_ERR_CORRUPT_CHUNK;
                    const auto* bytes = static_cast<const unsigned char*>(
                        decode.unpacked_buffer);
                    std::vector<const unsigned char*> channel(nch, nullptr);
                    const int first = std::max(start_y, y0),
                              end = std::min(start_y + info.height, y1);
                    const auto* pipeline =
                        static_cast<const Pipeline*>(decode.decoding_user_data);
                    if (!pipeline || !pipeline->filtered) {
                        for (int y = first; y < end; ++y) {
                            const unsigned char* line =
                                bytes + size_t(y - start_y) * line_bytes;
                            for (const auto& [k, c] : in_line)
                                channel[size_t(c)] = line + at[size_t(k)];
                            sink(y, x0, info.width, channel.data());
                        }
                        return EXR_ERR_SUCCESS;
                    }
                    // A ZIP chunk left filtered: each line's wanted
                    // channels unfiltered into a line of their own, the
                    // rest only summed past.
                    ZipUnfilter unfilter(bytes, decode.chunk.unpacked_size);
                    std::vector<size_t> taken_at(in_line.size());
                    size_t taken_bytes = 0;
                    for (size_t w = 0; w < in_line.size(); ++w) {
                        taken_at[w] = taken_bytes;
                        const int k = in_line[w].first;
                        taken_bytes +=
                            size_t(decode.channels[k].width) *
                            size_t(decode.channels[k].bytes_per_element);
                    }
                    std::vector<unsigned char> taken(taken_bytes);
                    for (size_t w = 0; w < in_line.size(); ++w)
                        channel[size_t(in_line[w].second)] =
                            taken.data() + taken_at[w];
                    unfilter.skip(size_t(first - start_y) * line_bytes);
                    for (int y = first; y < end; ++y) {
                        size_t pos = 0;
                        for (size_t w = 0; w < in_line.size(); ++w) {
                            const size_t k = size_t(in_line[w].first);
                            const size_t n =
                                (w + 1 < in_line.size() ? taken_at[w + 1]
                                                        : taken_bytes) -
                                taken_at[w];
                            unfilter.skip(at[k] - pos);
                            unfilter.take(n, taken.data() + taken_at[w]);
                            pos = at[k] + n;
                        }
                        unfilter.skip(line_bytes - pos);
                        sink(y, x0, info.width, channel.data());
                    }
                    return EXR_ERR_SUCCESS;
                };
            const exr_result_t r = decode_chunk(info, nullptr, 0, &visit);
            if (r != EXR_ERR_SUCCESS)
                failed.store(r);
        });
        if (failed.load() != EXR_ERR_SUCCESS) {
            error = exr_get_default_error_message(failed.load());
            return false;
        }
        return true;
    }

    /// Rows [y0, y1), the part's whole width, into `out`; false with
    /// `error` set when a chunk cannot be read or decoded.
    bool read(int y0, int y1, unsigned char* out, std::string& error) const
    {
        const int width = m_header.width();
        const size_t row_bytes = m_pixel_bytes * size_t(width);
        const bool tiled = m_header.tile_width > 0;
        std::vector<Piece> pieces;
        if (!this->pieces(y0, y1, pieces, error))
            return false;
        std::atomic<exr_result_t> failed{EXR_ERR_SUCCESS};
        parallel_for(int64_t(0), int64_t(pieces.size()), [&](int64_t i) {
            const Piece& p = pieces[size_t(i)];
            const int w = p.info.width, h = p.info.height;
            if (!fits(p))
                return failed.store(EXR_ERR_CORRUPT_CHUNK);
            // Straight into `out` when it holds all the chunk's rows,
            // else through a buffer of its own.
            const bool direct =
                !tiled && p.y0 >= y0 && p.y0 + h <= y1 && w == width;
            std::vector<unsigned char> own;
            unsigned char* base;
            size_t line;
            if (direct) {
                base = out + size_t(p.y0 - y0) * row_bytes;
                line = row_bytes;
            } else {
                line = m_pixel_bytes * size_t(w);
                own.resize(line * size_t(h));
                base = own.data();
            }
            const exr_result_t r = decode_chunk(p.info, base, line);
            if (r != EXR_ERR_SUCCESS)
                return failed.store(r);
            if (direct)
                return;
            for (int y = std::max(p.y0, y0); y < std::min(p.y0 + h, y1); ++y)
                std::memcpy(out + size_t(y - y0) * row_bytes +
                                size_t(p.x0 - m_header.data_window.xbegin) *
                                    m_pixel_bytes,
                            own.data() + size_t(y - p.y0) * line, line);
        });
        if (failed.load() != EXR_ERR_SUCCESS) {
            error = exr_get_default_error_message(failed.load());
            return false;
        }
        return true;
    }

private:
    /// A chunk, and where its first pixel is (Core gives a tile's indices).
    struct Piece {
        exr_chunk_info_t info;
        int x0, y0;
    };

    /// The chunks that hold rows [y0, y1): scanline blocks, or every tile
    /// of the tile rows (level 0).
    bool pieces(int y0, int y1, std::vector<Piece>& out,
                std::string& error) const
    {
        const Region& dw = m_header.data_window;
        exr_result_t rv = EXR_ERR_SUCCESS;
        if (m_header.tile_width <= 0) {
            const int lines = m_lines_per_chunk;
            for (int y = dw.ybegin + (y0 - dw.ybegin) / lines * lines;
                 rv == EXR_ERR_SUCCESS && y < y1; y += lines) {
                out.push_back({{}, dw.xbegin, y});
                rv = exr_read_scanline_chunk_info(m_context, m_part, y,
                                                  &out.back().info);
            }
        } else {
            const int tw = m_header.tile_width, th = m_header.tile_height;
            for (int ty = (y0 - dw.ybegin) / th;
                 rv == EXR_ERR_SUCCESS && dw.ybegin + ty * th < y1; ++ty)
                for (int tx = 0; rv == EXR_ERR_SUCCESS && tx * tw < dw.width();
                     ++tx) {
                    out.push_back(
                        {{}, dw.xbegin + tx * tw, dw.ybegin + ty * th});
                    rv = exr_read_tile_chunk_info(m_context, m_part, tx, ty, 0,
                                                  0, &out.back().info);
                }
        }
        if (rv != EXR_ERR_SUCCESS)
            error = exr_get_default_error_message(rv);
        return rv == EXR_ERR_SUCCESS;
    }

    /// The chunk's pixels lie within the part's rows (a scanline block is
    /// the whole width).
    bool fits(const Piece& p) const
    {
        const int w = p.info.width, h = p.info.height;
        if (w <= 0 || h <= 0)
            return false;
        if (m_header.tile_width <= 0)
            return w == m_header.width();
        return p.x0 - m_header.data_window.xbegin + w <= m_header.width();
    }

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
    static exr_result_t decompress_zip(exr_decode_pipeline_t* decode)
    {
        const uint64_t packed = decode->chunk.packed_size,
                       unpacked = decode->chunk.unpacked_size;
        if (packed == 0)
            return EXR_ERR_SUCCESS;
        if (packed == unpacked) { // stored as it is (Core shares the buffer)
            if (decode->unpacked_buffer != decode->packed_buffer)
                std::memcpy(decode->unpacked_buffer, decode->packed_buffer,
                            unpacked);
            return EXR_ERR_SUCCESS;
        }
        Pipeline& p = *static_cast<Pipeline*>(decode->decoding_user_data);
        if (!p.inflater)
            p.inflater.reset(libdeflate_alloc_decompressor());
        if (!p.inflater)
            return EXR_ERR_OUT_OF_MEMORY;
        if (p.leave_filtered) {
            size_t got = 0;
            p.filtered = libdeflate_zlib_decompress(
                             p.inflater.get(), decode->packed_buffer, packed,
                             decode->unpacked_buffer, unpacked,
                             &got) == LIBDEFLATE_SUCCESS &&
                         got == unpacked;
            return p.filtered ? EXR_ERR_SUCCESS : EXR_ERR_CORRUPT_CHUNK;
        }
        if (p.inflated.size() < unpacked)
            p.inflated.resize(unpacked);
        return undo_exr_zip(p.inflater.get(),
                            static_cast<const uint8_t*>(decode->packed_buffer),
                            packed, p.inflated.data(),
                            static_cast<uint8_t*>(decode->unpacked_buffer),
                            unpacked)
                   ? EXR_ERR_SUCCESS
                   : EXR_ERR_CORRUPT_CHUNK;
    }

    Pipeline* take_pipeline() const
    {
        std::lock_guard<std::mutex> lock(m_pipelines_mutex);
        if (m_free_pipelines.empty()) {
            m_pipelines.push_back(std::make_unique<Pipeline>());
            return m_pipelines.back().get();
        }
        Pipeline* p = m_free_pipelines.back();
        m_free_pipelines.pop_back();
        return p;
    }

    void give_back(Pipeline* p) const
    {
        std::lock_guard<std::mutex> lock(m_pipelines_mutex);
        m_free_pipelines.push_back(p);
    }

    using ChunkVisitor =
        std::function<exr_result_t(const exr_decode_pipeline_t&)>;

    // One chunk's channels into `base` (`line` bytes a row); or, with
    // `visit`, only decompressed, and handed to it before the pipeline's
    // buffers are reused.
    exr_result_t decode_chunk(const exr_chunk_info_t& info, unsigned char* base,
                              size_t line,
                              const ChunkVisitor* visit = nullptr) const
    {
        // Core needs somewhere to unpack to when choosing its routines; a
        // visited chunk is never unpacked.
        unsigned char unused[4];
        Pipeline* p = take_pipeline();
        exr_decode_pipeline_t& decode = p->decode;
        exr_result_t r =
            p->initialized
                ? exr_decoding_update(m_context, m_part, &info, &decode)
                : exr_decoding_initialize(m_context, m_part, &info, &decode);
        if (r == EXR_ERR_SUCCESS && !p->initialized) {
            decode.alloc_fn = &core_buffer_alloc;
            decode.free_fn = &core_buffer_free;
        }
        p->initialized = p->initialized || r == EXR_ERR_SUCCESS;
        if (r == EXR_ERR_SUCCESS) {
            for (int k = 0; k < decode.channel_count; ++k) {
                exr_coding_channel_info_t& ch = decode.channels[k];
                ch.decode_to_ptr = nullptr; // skipped
                for (size_t c = 0; c < m_channel.size(); ++c)
                    if (m_channel[c] == k) {
                        ch.decode_to_ptr = visit ? unused : base + m_offset[c];
                        ch.user_pixel_stride = int32_t(m_pixel_bytes);
                        ch.user_line_stride = int32_t(line);
                        ch.user_bytes_per_element =
                            m_as_float ? 4 : ch.bytes_per_element;
                        ch.user_data_type = m_as_float
                                                ? uint16_t(EXR_PIXEL_FLOAT)
                                                : ch.data_type;
                    }
            }
            r = exr_decoding_choose_default_routines(m_context, m_part,
                                                     &decode);
            p->leave_filtered = visit != nullptr;
            p->filtered = false;
            decode.decoding_user_data = p;
            if (r == EXR_ERR_SUCCESS && m_zip && decode.decompress_fn)
                decode.decompress_fn = &decompress_zip;
            if (visit)
                decode.unpack_and_convert_fn = nullptr;
            if (r == EXR_ERR_SUCCESS)
                r = exr_decoding_run(m_context, m_part, &decode);
            if (r == EXR_ERR_SUCCESS && visit)
                r = (*visit)(decode);
        }
        if (r != EXR_ERR_SUCCESS && p->initialized) {
            // A failed pipeline is not reused.
            exr_decoding_destroy(m_context, &decode);
            decode = exr_decode_pipeline_t{};
            p->initialized = false;
        }
        give_back(p);
        return r;
    }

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

} // namespace

std::vector<unsigned char>
read_rows_through_core(const CoreFile& core, const PartHeader& header, int part,
                       int y0, int y1, int chbegin, int chend,
                       std::optional<SampleType> as, std::string& error,
                       bool& usable)
{
    CoreRows rows(core, header, part, chbegin, chend, as);
    usable = rows.usable();
    if (!usable)
        return {};
    std::vector<unsigned char> out(rows.pixel_bytes() * size_t(header.width()) *
                                   size_t(y1 - y0));
    if (!rows.read(y0, y1, out.data(), error))
        out.clear();
    return out;
}

GBufferDecoder GBufferFile::decoder(const AovMapping& mapping,
                                    const std::vector<RoleRequest>& roles,
                                    const ColorConversion& convert) const
{
    check_flat();
    return GBufferDecoder(*this, mapping, roles, convert);
}

GBufferDecoder::GBufferDecoder(const GBufferFile& file,
                               const AovMapping& mapping,
                               std::vector<RoleRequest> roles,
                               ColorConversion convert)
    : m_file(&file), m_mapping(&mapping), m_roles(std::move(roles)),
      m_convert(std::move(convert)), m_by_part(file.m_parts.size())
{
    // Every part used must cover the same pixels, and a role's channels
    // must share a part (a layer always does).
    int first_part = -1;
    for (const auto& [role, storage] : m_roles) {
        const RoleBinding& b = *mapping[role];
        for (int k = 0; k < int(b.channels.size()); ++k) {
            const ChannelInfo& ci = file.m_channels[b.channels[k]];
            const int part = ci.subimage;
            const int role_part = file.m_channels[b.channels[0]].subimage;
            if (part != role_part)
                fail(ErrorKind::Input,
                     "{}: the {} channels are split over parts {} and {}; "
                     "expected them in one part",
                     file.m_name, role_name(role), role_part, part);
            if (first_part < 0)
                first_part = part;
            const Region& a = file.m_parts[size_t(first_part)].data_window;
            const Region& s = file.m_parts[size_t(part)].data_window;
            if (a != s)
                fail(ErrorKind::Input,
                     "{}: parts {} and {} have different data windows "
                     "({}x{}+{}+{} and {}x{}+{}+{}); expected every part "
                     "used ({}) to cover the same pixels",
                     file.m_name, first_part, part, a.width(), a.height(),
                     a.xbegin, a.ybegin, s.width(), s.height(), s.xbegin,
                     s.ybegin, role_name(role));
            m_by_part[size_t(part)].push_back({ci.channel, role, k});
        }
    }
    m_base_part = first_part < 0 ? 0 : first_part;
}

GBuffer GBufferDecoder::make_window(int capacity_rows) const
{
    const PartHeader& base = m_file->m_parts[size_t(m_base_part)];
    GBuffer gb(base.data_window, base.display_window, capacity_rows);
    gb.source = m_file->m_name;
    gb.metadata = base.metadata;
    if (m_mapping->has(Role::Position))
        gb.position_space = (*m_mapping)[Role::Position]->space;
    if (m_mapping->has(Role::Normal))
        gb.normal_space = (*m_mapping)[Role::Normal]->space;
    // Only colour triples have a luminance or need no more than half.
    for (const auto& [role, storage] : m_roles) {
        const bool triple = role_channel_count(role) == 3;
        const bool reduce = triple && storage == Storage::Luminance;
        const bool half = triple && storage == Storage::Half;
        gb.allocate(role, reduce ? 1 : 0, /*zero_fill=*/false, half);
    }
    return gb;
}

GBuffer GBufferDecoder::read_all() const
{
    GBuffer gb = make_window(m_file->m_parts[size_t(m_base_part)].height());
    const int end = gb.data_window().yend;
    gb.slide_rows(gb.data_window().ybegin, end);
    read_rows(gb, gb.data_window().ybegin, end);
    return gb;
}

void GBufferDecoder::read_rows(GBuffer& gb, int y0, int y1) const
{
    for (int part = 0; part < int(m_by_part.size()); ++part)
        if (!m_by_part[size_t(part)].empty() && y1 > y0)
            read_part_rows(gb, part, y0, y1);
}

// One part's decode of a range of rows: the native layout of the channels
// it reads and the roles they feed. Core's chunks are unpacked line by
// line as they are decoded (run_lines); what Core cannot read goes
// through OpenEXR's C++ library in blocks of 32 rows, the next block
// decoded on a thread of its own while this one is unpacked. Tiled files
// are read in whole tile rows, from the tile row that holds the first row.
class GBufferDecoder::PartDecode {
public:
    PartDecode(const GBufferFile& file, const CoreFile* core,
               const PartHeader& header, const std::string& name, int part,
               const std::vector<Target>& targets,
               const std::vector<RoleRequest>& roles, const GBuffer& gb,
               bool converting)
        : m_file(file), m_header(header), m_name(name), m_part(part),
          m_targets(targets)
    {
        m_chbegin = header.channel_count();
        for (const Target& t : targets) {
            m_chbegin = std::min(m_chbegin, t.channel);
            m_chend = std::max(m_chend, t.channel + 1);
        }
        for (int c = m_chbegin; c < m_chend; ++c) {
            m_format.push_back(header.channels[size_t(c)].type);
            m_offset.push_back(m_pixel_bytes);
            m_pixel_bytes += sample_bytes(m_format.back());
        }
        for (const Target& t : targets)
            m_wanted.push_back(t.channel - m_chbegin);
        std::sort(m_wanted.begin(), m_wanted.end());
        m_wanted.erase(std::unique(m_wanted.begin(), m_wanted.end()),
                       m_wanted.end());
        // Colour roles (and those stored as half or luminance) go through a
        // staging block, converted, then stored; data roles go straight
        // into their plane.
        for (const RoleRequest& request : roles)
            for (const Target& t : targets)
                if (t.role == request.role) {
                    const RolePlane& plane = gb.plane(t.role);
                    const int channels = role_channel_count(t.role);
                    const bool converted = role_is_color(t.role) && converting;
                    // Planes of floats, halves or (of three) luminance.
                    const bool kernel_plane =
                        plane.channels == channels ||
                        (plane.channels == 1 && channels == 3 && !plane.half);
                    std::optional<HalfChannels> halves;
                    if (channels <= 3 && kernel_plane)
                        halves = half_channels_of(t.role, channels);
                    const bool staged =
                        converted ||
                        (!halves && (plane.channels != channels || plane.half));
                    m_outs.push_back({t.role, staged, halves, {}});
                    break;
                }
        m_tiled = header.tile_width > 0;
        m_block =
            m_tiled ? std::max(1, 32 / header.tile_height) * header.tile_height
                    : 32;
        if (core) {
            auto reader = std::make_unique<CoreRows>(
                *core, header, part, m_chbegin, m_chend, std::nullopt);
            if (reader->usable())
                m_core = std::move(reader);
        }
    }

    void run(GBuffer& gb, int y0, int y1, const ColorConversion& convert)
    {
        if (m_core && m_core->lines()) {
            run_lines(gb, y0, y1, convert);
            return;
        }
        const int first = m_tiled ? m_header.data_window.ybegin +
                                        (y0 - m_header.data_window.ybegin) /
                                            m_header.tile_height *
                                            m_header.tile_height
                                  : y0;
        Block current, next;
        read_block(current, first, gb.width());
        while (true) {
            check(current);
            const bool more = current.b1 < y1;
            std::thread prefetch;
            if (more)
                prefetch = std::thread(
                    [&] { read_block(next, current.b1, gb.width()); });
            try {
                const int r0 = std::max(current.b0, y0),
                          r1 = std::min(current.b1, y1);
                unpack(current, gb, r0, r1);
                for (RoleOut& out : m_outs)
                    if (out.staged && role_is_color(out.role) && convert)
                        convert(out.role, out.staging.data(), gb.width(),
                                r1 - r0, role_channel_count(out.role));
                store_staged(gb, r0, r1);
            } catch (...) {
                if (prefetch.joinable())
                    prefetch.join();
                throw;
            }
            if (!more)
                return;
            prefetch.join();
            std::swap(current, next);
        }
    }

private:
    struct Block {
        int b0 = 0, b1 = 0;
        std::vector<unsigned char, UninitialisedAllocator<unsigned char>> bytes;
        bool ok = true;
        std::string error;
    };
    /// The channel of each component of a role (up to three).
    using HalfChannels = std::array<int, 3>;
    struct RoleOut {
        Role role;
        bool staged;
        // Where each component comes from one half channel: the role is
        // unpacked by the vector kernels, all its components at once, into
        // its plane as it is stored (floats, halves or luminance).
        std::optional<HalfChannels> half_channels;
        PixelVector staging;
    };
    void read_block(Block& block, int b0, int width) const
    {
        block.b0 = b0;
        block.b1 = std::min(b0 + m_block,
                            m_header.data_window.ybegin + m_header.height());
        // Sized by the rows the part has, not the block: a tile taller than
        // the part (a bad header can claim millions of rows) must not
        // become an allocation of that size.
        block.bytes.resize(m_pixel_bytes * size_t(width) *
                           size_t(std::max(0, block.b1 - block.b0)));
        if (m_core) {
            block.ok = m_core->read(block.b0, block.b1, block.bytes.data(),
                                    block.error);
            return;
        }
        block.ok = m_file.read_rows_openexr(m_part, block.b0, block.b1,
                                            m_chbegin, m_chend, std::nullopt,
                                            block.bytes.data(), block.error);
    }

    void check(const Block& block) const
    {
        if (!block.ok)
            fail_rows(block.b0, block.b1, block.error);
    }

    [[noreturn]] void fail_rows(int b0, int b1, const std::string& error) const
    {
        fail(ErrorKind::Input,
             "{}: could not decode rows {}..{} of part {}; the file is "
             "probably truncated or corrupt: {}",
             m_name, b0, b1 - 1, m_part,
             error.empty() ? "unknown OpenEXR error" : error);
    }

    // Parts through Core: blocks of whole chunks (scanline blocks, or rows
    // of tiles), each chunk's lines unpacked into the planes straight from
    // its decompressed bytes by the task that decoded it, so the channels
    // are copied once (tiles were decoded into pixels, copied into rows,
    // then unpacked: 1080p tiled ZIP 0.35 -> 0.20 s). Staged
    // roles go through a row of the task's own when nothing is converted
    // (1080p decode 0.215 -> 0.205 s, 7 MB less to fault in), else through
    // staging blocks, converted and stored a block at a time. Blocks of 128
    // rows (8 ZIP chunks): fewer waits for the slowest chunk of a block
    // than at 64 (0.238 -> 0.219 s).
    void run_lines(GBuffer& gb, int y0, int y1, const ColorConversion& convert)
    {
        const int per_chunk = m_core->lines_per_chunk();
        // Without a conversion a block is only a wait for its slowest
        // chunk, so the whole range is one.
        const int block_rows =
            convert ? std::max(per_chunk, 128) / per_chunk * per_chunk
                    : (y1 - y0) + per_chunk;
        const size_t width = size_t(gb.width());
        // Without a colour conversion, a staged row is stored by the task
        // that unpacked it, from a row of its own, while it is in cache:
        // no staging blocks to fault in, no pass over them.
        std::vector<size_t> row_at(m_outs.size(), 0);
        size_t row_floats = 0;
        for (size_t i = 0; i < m_outs.size(); ++i)
            if (m_outs[i].staged) {
                row_at[i] = row_floats;
                row_floats +=
                    width * size_t(role_channel_count(m_outs[i].role));
            }
        for (int b0 = y0; b0 < y1;) {
            const int chunk0 =
                m_header.data_window.ybegin +
                (b0 - m_header.data_window.ybegin) / per_chunk * per_chunk;
            const int b1 = std::min(y1, chunk0 + block_rows);
            if (convert)
                for (RoleOut& out : m_outs)
                    if (out.staged)
                        out.staging.resize(
                            size_t(b1 - b0) * width *
                            size_t(role_channel_count(out.role)));
            std::string error;
            if (!m_core->read_lines(
                    b0, b1, m_wanted,
                    [&](int y, int x0, int n,
                        const unsigned char* const* channel) {
                        const auto source = [&](int c) {
                            return std::pair(
                                channel[c - m_chbegin],
                                sample_bytes(m_format[size_t(c - m_chbegin)]));
                        };
                        if (convert) {
                            unpack_row(gb, y, x0, size_t(n), b0, source);
                            return;
                        }
                        thread_local std::vector<float> row;
                        row.resize(row_floats);
                        const auto staged = [&](const RoleOut& out) {
                            return row.data() +
                                   row_at[size_t(&out - m_outs.data())];
                        };
                        unpack_row_to(gb, y, x0, size_t(n), source, staged);
                        store_staged_row(gb, y, x0, size_t(n), staged);
                    },
                    error))
                fail_rows(b0, b1, error);
            if (convert) {
                for (RoleOut& out : m_outs)
                    if (out.staged && role_is_color(out.role))
                        convert(out.role, out.staging.data(), gb.width(),
                                b1 - b0, role_channel_count(out.role));
                store_staged(gb, b0, b1);
            }
            b0 = b1;
        }
    }

    // Pixels [x0, x0 + n) of row y into the planes, or their staging
    // blocks (which start at row r0): `source(channel)` gives where the
    // channel's value at x0 is and how many bytes apart its values are.
    template <class Source>
    void unpack_row(GBuffer& gb, int y, int x0, size_t n, int r0,
                    const Source& source)
    {
        const size_t offset = size_t(x0 - gb.data_window().xbegin);
        unpack_row_to(gb, y, x0, n, source, [&](RoleOut& out) {
            const size_t nch = size_t(role_channel_count(out.role));
            return out.staging.data() +
                   (size_t(y - r0) * size_t(gb.width()) + offset) * nch;
        });
    }

    // unpack_row() with the staged roles' row at `staged(out)`, whose
    // pixel x0 it is.
    template <class Source, class Staged>
    void unpack_row_to(GBuffer& gb, int y, int x0, size_t n,
                       const Source& source, const Staged& staged)
    {
        for (RoleOut& out : m_outs) {
            const size_t nch = size_t(role_channel_count(out.role));
            const bool id =
                out.role == Role::ObjectId || out.role == Role::MaterialId;
            if (out.half_channels) {
                const int channels = int(nch);
                const unsigned char* runs[3] = {};
                size_t stride = 0;
                for (int c = 0; c < channels; ++c)
                    std::tie(runs[c], stride) =
                        source((*out.half_channels)[size_t(c)]);
                const RolePlane& plane = gb.plane(out.role);
                if (out.staged)
                    unpack::halves_to_floats(runs, stride, channels,
                                             staged(out), n, id);
                else if (plane.half)
                    unpack::halves_to_halves(runs, stride, channels,
                                             gb.half_at(out.role, x0, y), n);
                else if (plane.channels == channels)
                    unpack::halves_to_floats(runs, stride, channels,
                                             gb.at(out.role, x0, y), n, id);
                else
                    unpack::halves_to_luminance(runs, stride,
                                                gb.at(out.role, x0, y), n);
                continue;
            }
            float* dst = out.staged ? staged(out) : gb.at(out.role, x0, y);
            for (const Target& t : m_targets)
                if (t.role == out.role) {
                    const auto [src, stride] = source(t.channel);
                    unpack::decode_channel(
                        src, m_format[size_t(t.channel - m_chbegin)], stride,
                        dst + t.component, nch, n, id);
                }
        }
    }

    // Rows [r0, r1) of the block into the planes, or their staging blocks.
    void unpack(const Block& block, GBuffer& gb, int r0, int r1)
    {
        const size_t width = size_t(gb.width());
        for (RoleOut& out : m_outs)
            if (out.staged)
                out.staging.resize(size_t(r1 - r0) * width *
                                   size_t(role_channel_count(out.role)));
        const unsigned char* start =
            block.bytes.data() + size_t(r0 - block.b0) * width * m_pixel_bytes;
        parallel_for(r0, r1, [&](int64_t y) {
            const unsigned char* src =
                start + size_t(y - r0) * width * m_pixel_bytes;
            unpack_row(
                gb, int(y), gb.data_window().xbegin, width, r0, [&](int c) {
                    return std::pair(src + m_offset[size_t(c - m_chbegin)],
                                     m_pixel_bytes);
                });
        });
    }

    // The staged rows into their planes: as half, as floats, or reduced
    // to luminance.
    void store_staged(GBuffer& gb, int r0, int r1) const
    {
        const size_t width = size_t(gb.width());
        parallel_for(r0, r1, [&](int64_t y) {
            store_staged_row(gb, int(y), gb.data_window().xbegin, width,
                             [&](const RoleOut& out) {
                                 return out.staging.data() +
                                        size_t(y - r0) * width *
                                            size_t(
                                                role_channel_count(out.role));
                             });
        });
    }

    // Pixels [x0, x0 + n) of row y of the staged roles, at `staged(out)`,
    // into their planes.
    template <class Staged>
    void store_staged_row(GBuffer& gb, int y, int x0, size_t n,
                          const Staged& staged) const
    {
        for (const RoleOut& out : m_outs) {
            if (!out.staged)
                continue;
            RolePlane& plane = gb.plane(out.role);
            const size_t nch = size_t(role_channel_count(out.role));
            const float* src = staged(out);
            if (plane.half) {
                unpack::store_halves(src, gb.half_at(out.role, x0, y), n * nch);
                continue;
            }
            float* dst = gb.at(out.role, x0, y);
            if (size_t(plane.channels) == nch)
                std::memcpy(dst, src, n * nch * sizeof(float));
            else
                for (size_t i = 0; i < n; ++i)
                    dst[i] =
                        luminance(src[3 * i], src[3 * i + 1], src[3 * i + 2]);
        }
    }

    // The half channel of this part each of the role's `channels` (up to
    // three) components comes from; none unless every component comes
    // from exactly one.
    std::optional<HalfChannels> half_channels_of(Role role, int channels) const
    {
        HalfChannels from{-1, -1, -1};
        for (const Target& t : m_targets)
            if (t.role == role) {
                if (t.component < 0 || t.component >= channels ||
                    from[size_t(t.component)] >= 0 ||
                    m_format[size_t(t.channel - m_chbegin)] != SampleType::Half)
                    return std::nullopt;
                from[size_t(t.component)] = t.channel;
            }
        for (int c = 0; c < channels; ++c)
            if (from[size_t(c)] < 0)
                return std::nullopt;
        return from;
    }

    const GBufferFile& m_file;
    const PartHeader& m_header;
    const std::string& m_name;
    const int m_part;
    const std::vector<Target>& m_targets;
    int m_chbegin = 0, m_chend = 0;
    std::vector<SampleType> m_format; // per channel of the range
    std::vector<int> m_wanted;        // the channels of the range targets read
    std::vector<size_t> m_offset; // per channel of the range, in a native pixel
    size_t m_pixel_bytes = 0;
    std::vector<RoleOut> m_outs;
    bool m_tiled = false;
    int m_block = 32;
    std::unique_ptr<CoreRows> m_core; // null: OpenEXR's C++ library decodes
};

void GBufferDecoder::read_part_rows(GBuffer& gb, int part, int y0, int y1) const
{
    PartDecode decode(*m_file, m_file->m_core.get(),
                      m_file->m_parts[size_t(part)], m_file->m_name, part,
                      m_by_part[size_t(part)], m_roles, gb, bool(m_convert));
    decode.run(gb, y0, y1, m_convert);
}

} // namespace comicpass
