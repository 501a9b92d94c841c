// comicpass: one part's rows decoded into the G-buffer's planes, through
// OpenEXR Core a chunk's lines at a time, or OpenEXR's C++ library in
// blocks.
#include "gbuffer/gbuffer_file.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <memory>
#include <optional>
#include <thread>
#include <tuple>

#include <Imath/half.h>

#include <comicpass/error.h>

#include "exr/core_file.h"
#include "exr/core_rows.h"
#include "exr/sample_unpack.h"
#include "util/luminance.h"
#include "util/parallel.h"

namespace comicpass {

// One part's decode of a range of rows: the native layout of the channels
// it reads and the roles they feed. Core's chunks are unpacked line by
// line as they are decoded (run_lines); what Core cannot read goes
// through OpenEXR's C++ library in blocks of 32 rows, the next block
// decoded on a thread of its own while this one is unpacked. Tiled files
// are read in whole tile rows, from the tile row that holds the first row.
class GBufferDecoder::PartDecode {
    // An extra plane of the G-buffer, its channels in this part, and how
    // they are reduced (an empty function: they are not).
    struct Extra {
        size_t index;
        int chbegin, chend;
        const ExtraChannels::Reduce* reduce;
    };

public:
    PartDecode(const GBufferFile& file, const CoreFile* core,
               const PartHeader& header, const std::string& name, int part,
               const std::vector<Target>& targets,
               const std::vector<RoleRequest>& roles, const GBuffer& gb,
               bool converting, const std::vector<ExtraChannels>& extras)
        : m_file(file), m_header(header), m_name(name), m_part(part),
          m_targets(targets)
    {
        m_chbegin = header.channel_count();
        for (const Target& t : targets) {
            m_chbegin = std::min(m_chbegin, t.channel);
            m_chend = std::max(m_chend, t.channel + 1);
        }
        for (size_t e = 0; e < extras.size(); ++e)
            if (extras[e].part == part) {
                m_extras.push_back(
                    {e, extras[e].chbegin, extras[e].chend, &extras[e].reduce});
                m_chbegin = std::min(m_chbegin, extras[e].chbegin);
                m_chend = std::max(m_chend, extras[e].chend);
            }
        for (int c = m_chbegin; c < m_chend; ++c) {
            m_format.push_back(header.channels[size_t(c)].type);
            m_offset.push_back(m_pixel_bytes);
            m_pixel_bytes += sample_bytes(m_format.back());
        }
        for (const Target& t : targets)
            m_wanted.push_back(t.channel - m_chbegin);
        for (const Extra& e : m_extras)
            for (int c = e.chbegin; c < e.chend; ++c)
                m_wanted.push_back(c - m_chbegin);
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
    // are copied once. Staged roles go through a row of the task's own when
    // nothing is converted (no staging blocks to fault in), else through
    // staging blocks, converted and stored a block at a time. Blocks of 128
    // rows (8 ZIP chunks): fewer waits for the slowest chunk of a block.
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
        // Extra channels bit for bit, as IDs are, or reduced.
        for (const Extra& e : m_extras) {
            const size_t nch = size_t(e.chend - e.chbegin);
            if (*e.reduce) {
                reduce_row(e, n, source, gb.extra_at(e.index, x0, y));
                continue;
            }
            float* dst = gb.extra_at(e.index, x0, y);
            for (int c = e.chbegin; c < e.chend; ++c) {
                const auto [src, stride] = source(c);
                unpack::decode_channel(src, m_format[size_t(c - m_chbegin)],
                                       stride, dst + (c - e.chbegin), nch, n,
                                       true);
            }
        }
    }

    // A row of a reduced extra's channels, read where they were decoded
    // when all are floats with one stride (they always are in a
    // Cryptomatte), else through a row of floats of the task's own.
    template <class Source>
    void reduce_row(const Extra& e, size_t n, const Source& source,
                    float* out) const
    {
        const size_t nch = size_t(e.chend - e.chbegin);
        std::vector<const unsigned char*> channel(nch);
        size_t stride = 0;
        bool direct = true;
        for (size_t c = 0; c < nch; ++c) {
            const int at = e.chbegin + int(c);
            const auto [src, step] = source(at);
            channel[c] = src;
            direct &= m_format[size_t(at - m_chbegin)] == SampleType::Float &&
                      (c == 0 || step == stride);
            stride = step;
        }
        if (direct) {
            (*e.reduce)(channel.data(), stride, n, out);
            return;
        }
        thread_local std::vector<float> floats;
        floats.resize(n * nch);
        for (size_t c = 0; c < nch; ++c) {
            const int at = e.chbegin + int(c);
            unpack::decode_channel(channel[c], m_format[size_t(at - m_chbegin)],
                                   source(at).second, floats.data() + c * n, 1,
                                   n, true);
            channel[c] =
                reinterpret_cast<const unsigned char*>(floats.data() + c * n);
        }
        (*e.reduce)(channel.data(), sizeof(float), n, out);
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
    std::vector<Extra> m_extras;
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

int GBufferDecoder::rows_per_chunk() const
{
    int rows = 1;
    for (int part = 0; part < int(m_by_part.size()); ++part) {
        if (!decodes_part(part))
            continue;
        const PartHeader& header = m_file->m_parts[size_t(part)];
        int32_t lines = 1;
        if (header.tile_width > 0)
            lines = header.tile_height;
        else if (exr_get_scanlines_per_chunk(m_file->m_core->context(), part,
                                             &lines) != EXR_ERR_SUCCESS)
            lines = 1;
        rows = std::max(rows, int(lines));
    }
    return rows;
}

void GBufferDecoder::read_part_rows(GBuffer& gb, int part, int y0, int y1) const
{
    PartDecode decode(*m_file, m_file->m_core.get(),
                      m_file->m_parts[size_t(part)], m_file->m_name, part,
                      m_by_part[size_t(part)], m_roles, gb, bool(m_convert),
                      m_extras);
    decode.run(gb, y0, y1, m_convert);
}

} // namespace comicpass
