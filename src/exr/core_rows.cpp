// comicpass: rows of a part decoded through OpenEXR's Core C API.
#include "exr/core_rows.h"

#include <algorithm>
#include <atomic>
#include <cstring>

#include "exr/zip.h"
#include "util/parallel.h"

namespace comicpass {

namespace {

// OpenEXR Core's buffers for a chunk (packed, unpacked, scratch: megabytes
// each for a wide G-buffer, a few pipelines a frame) in pixel memory, so on
// huge pages, faulted in once rather than page by page. One of 128 KB up
// (which malloc maps afresh, page by page, each time) gets a whole huge
// page too, as Core asks for a new one whenever a chunk is larger than the
// pipeline's last. Smaller ones stay malloc's, reused from its heap: a
// small frame's buffers would otherwise cost it megabytes.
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

} // namespace

CoreRows::CoreRows(const CoreFile& core, const PartHeader& header, int part,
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
    m_zip =
        exr_get_compression(m_context, part, &compression) == EXR_ERR_SUCCESS &&
        (compression == EXR_COMPRESSION_ZIP ||
         compression == EXR_COMPRESSION_ZIPS);
    // Each channel's Core index, by name; every one must be there, at
    // full resolution.
    const exr_attr_chlist_t* list = nullptr;
    if (chend <= chbegin ||
        exr_get_channels(m_context, part, &list) != EXR_ERR_SUCCESS || !list)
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

CoreRows::~CoreRows()
{
    for (const std::unique_ptr<Pipeline>& p : m_pipelines)
        if (p->initialized)
            exr_decoding_destroy(m_context, &p->decode);
}

namespace {

// Where each channel's values start in a chunk's line, and the line's size.
size_t line_layout(const exr_decode_pipeline_t& decode, std::vector<size_t>& at)
{
    at.assign(size_t(decode.channel_count), 0);
    size_t line_bytes = 0;
    for (int k = 0; k < decode.channel_count; ++k) {
        at[size_t(k)] = line_bytes;
        line_bytes += size_t(decode.channels[k].width) *
                      size_t(decode.channels[k].bytes_per_element);
    }
    return line_bytes;
}

} // namespace

exr_result_t CoreRows::sink_chunk_lines(const exr_decode_pipeline_t& decode,
                                        const Piece& piece, int y0, int y1,
                                        const ChannelOrder& in_line,
                                        const LineSink& sink) const
{
    const exr_chunk_info_t& info = piece.info;
    std::vector<size_t> at;
    const size_t line_bytes = line_layout(decode, at);
    // Never past what Core decompressed (its size is the header's, and Core
    // checks the chunk fills it).
    if (!decode.unpacked_buffer ||
        line_bytes * size_t(info.height) > decode.chunk.unpacked_size)
        return EXR_ERR_CORRUPT_CHUNK;
    const auto* bytes =
        static_cast<const unsigned char*>(decode.unpacked_buffer);
    std::vector<const unsigned char*> channel(m_channel.size(), nullptr);
    const int first = std::max(piece.y0, y0),
              end = std::min(piece.y0 + info.height, y1);
    const auto* pipeline =
        static_cast<const Pipeline*>(decode.decoding_user_data);
    if (pipeline && pipeline->filtered)
        return sink_filtered_lines(decode, piece, first, end, in_line, at,
                                   line_bytes, sink);
    for (int y = first; y < end; ++y) {
        const unsigned char* line = bytes + size_t(y - piece.y0) * line_bytes;
        for (const auto& [k, c] : in_line)
            channel[size_t(c)] = line + at[size_t(k)];
        sink(y, piece.x0, info.width, channel.data());
    }
    return EXR_ERR_SUCCESS;
}

// A ZIP chunk left filtered: each line's wanted channels unfiltered into a
// line of their own, the rest only summed past.
exr_result_t CoreRows::sink_filtered_lines(const exr_decode_pipeline_t& decode,
                                           const Piece& piece, int first,
                                           int end, const ChannelOrder& in_line,
                                           const std::vector<size_t>& at,
                                           size_t line_bytes,
                                           const LineSink& sink) const
{
    ZipUnfilter unfilter(
        static_cast<const unsigned char*>(decode.unpacked_buffer),
        decode.chunk.unpacked_size);
    std::vector<size_t> taken_at(in_line.size());
    size_t taken_bytes = 0;
    for (size_t w = 0; w < in_line.size(); ++w) {
        taken_at[w] = taken_bytes;
        const int k = in_line[w].first;
        taken_bytes += size_t(decode.channels[k].width) *
                       size_t(decode.channels[k].bytes_per_element);
    }
    // A line of the wanted channels: a task's own, reused, as one of a wide
    // G-buffer is past malloc's mapping threshold (fresh pages each chunk).
    thread_local std::vector<unsigned char,
                             UninitialisedAllocator<unsigned char>>
        taken;
    taken.resize(taken_bytes);
    std::vector<const unsigned char*> channel(m_channel.size(), nullptr);
    for (size_t w = 0; w < in_line.size(); ++w)
        channel[size_t(in_line[w].second)] = taken.data() + taken_at[w];
    unfilter.skip(size_t(first - piece.y0) * line_bytes);
    for (int y = first; y < end; ++y) {
        size_t pos = 0;
        for (size_t w = 0; w < in_line.size(); ++w) {
            const size_t k = size_t(in_line[w].first);
            const size_t n =
                (w + 1 < in_line.size() ? taken_at[w + 1] : taken_bytes) -
                taken_at[w];
            unfilter.skip(at[k] - pos);
            unfilter.take(n, taken.data() + taken_at[w]);
            pos = at[k] + n;
        }
        unfilter.skip(line_bytes - pos);
        sink(y, piece.x0, piece.info.width, channel.data());
    }
    return EXR_ERR_SUCCESS;
}

bool CoreRows::read_lines(int y0, int y1, const std::vector<int>& wanted,
                          const LineSink& sink, std::string& error) const
{
    // The wanted channels in the order of their bytes in a line.
    ChannelOrder in_line;
    for (int c : wanted)
        in_line.emplace_back(m_channel[size_t(c)], c);
    std::sort(in_line.begin(), in_line.end());
    std::vector<Piece> chunks;
    if (!pieces(y0, y1, chunks, error))
        return false;
    std::atomic<exr_result_t> failed{EXR_ERR_SUCCESS};
    parallel_for(int64_t(0), int64_t(chunks.size()), [&](int64_t i) {
        const Piece& piece = chunks[size_t(i)];
        if (!fits(piece))
            return failed.store(EXR_ERR_CORRUPT_CHUNK);
        const ChunkVisitor visit = [&](const exr_decode_pipeline_t& decode) {
            return sink_chunk_lines(decode, piece, y0, y1, in_line, sink);
        };
        const exr_result_t r = decode_chunk(piece.info, nullptr, 0, &visit);
        if (r != EXR_ERR_SUCCESS)
            failed.store(r);
    });
    if (failed.load() != EXR_ERR_SUCCESS) {
        error = exr_get_default_error_message(failed.load());
        return false;
    }
    return true;
}

bool CoreRows::read(int y0, int y1, unsigned char* out,
                    std::string& error) const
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

bool CoreRows::pieces(int y0, int y1, std::vector<Piece>& out,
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
                out.push_back({{}, dw.xbegin + tx * tw, dw.ybegin + ty * th});
                rv = exr_read_tile_chunk_info(m_context, m_part, tx, ty, 0, 0,
                                              &out.back().info);
            }
    }
    if (rv != EXR_ERR_SUCCESS)
        error = exr_get_default_error_message(rv);
    return rv == EXR_ERR_SUCCESS;
}

bool CoreRows::fits(const Piece& p) const
{
    const int w = p.info.width, h = p.info.height;
    if (w <= 0 || h <= 0)
        return false;
    if (m_header.tile_width <= 0)
        return w == m_header.width();
    return p.x0 - m_header.data_window.xbegin + w <= m_header.width();
}

exr_result_t CoreRows::decompress_zip(exr_decode_pipeline_t* decode)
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
        p.filtered =
            libdeflate_zlib_decompress(p.inflater.get(), decode->packed_buffer,
                                       packed, decode->unpacked_buffer,
                                       unpacked, &got) == LIBDEFLATE_SUCCESS &&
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

CoreRows::Pipeline* CoreRows::take_pipeline() const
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

void CoreRows::give_back(Pipeline* p) const
{
    std::lock_guard<std::mutex> lock(m_pipelines_mutex);
    m_free_pipelines.push_back(p);
}

exr_result_t CoreRows::decode_chunk(const exr_chunk_info_t& info,
                                    unsigned char* base, size_t line,
                                    const ChunkVisitor* visit) const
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
                    ch.user_data_type =
                        m_as_float ? uint16_t(EXR_PIXEL_FLOAT) : ch.data_type;
                }
        }
        r = exr_decoding_choose_default_routines(m_context, m_part, &decode);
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

} // namespace comicpass
