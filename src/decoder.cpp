// comicpass: decode the roles a plan asks for, whole or rows at a time,
// each stored as the plan asks.
#include <comicpass/gbuffer_reader.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>
#include <type_traits>

#include <Imath/half.h>
#include <OpenImageIO/parallel.h>

#include <comicpass/error.h>

namespace comicpass {

namespace {

// Renderers write NaN and Inf; passes must never see them. Infinity (depth
// of the background) becomes a large finite value, NaN becomes 0.
inline float sanitize(float v)
{
    if (std::isnan(v))
        return 0.0f;
    return std::clamp(v, -1e30f, 1e30f);
}

// One channel of n interleaved native pixels (`pixel_bytes` apart) into
// floats `stride` apart.
template <class T>
void decode_run(const unsigned char* src, size_t pixel_bytes, float* dst,
                size_t stride, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        T v;
        std::memcpy(&v, src + i * pixel_bytes, sizeof(T));
        if constexpr (std::is_same_v<T, uint32_t>)
            dst[i * stride] = float(v); // IDs keep their value (OIIO would
                                        // normalise them to 0..1)
        else
            dst[i * stride] = sanitize(float(v));
    }
}

void decode_channel(const unsigned char* src, OIIO::TypeDesc format,
                    size_t pixel_bytes, float* dst, size_t stride, size_t n)
{
    switch (format.basetype) {
    case OIIO::TypeDesc::HALF:
        decode_run<Imath::half>(src, pixel_bytes, dst, stride, n);
        break;
    case OIIO::TypeDesc::FLOAT:
        decode_run<float>(src, pixel_bytes, dst, stride, n);
        break;
    case OIIO::TypeDesc::UINT:
        decode_run<uint32_t>(src, pixel_bytes, dst, stride, n);
        break;
    default:
        for (size_t i = 0; i < n; ++i)
            dst[i * stride] = 0.0f;
    }
}

} // namespace

GBufferDecoder GBufferFile::decoder(const AovMapping& mapping,
                                    const std::vector<RoleRequest>& roles,
                                    const ColorConversion& convert) const
{
    return GBufferDecoder(*this, mapping, roles, convert);
}

GBufferDecoder::GBufferDecoder(const GBufferFile& file,
                               const AovMapping& mapping,
                               std::vector<RoleRequest> roles,
                               ColorConversion convert)
    : m_file(&file), m_mapping(&mapping), m_roles(std::move(roles)),
      m_convert(std::move(convert)), m_by_part(file.m_specs.size())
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
            const OIIO::ImageSpec& a = file.m_specs[first_part];
            const OIIO::ImageSpec& s = file.m_specs[part];
            if (pixel_window(OIIO::get_roi(a)) !=
                pixel_window(OIIO::get_roi(s)))
                fail(ErrorKind::Input,
                     "{}: parts {} and {} have different data windows "
                     "({}x{}+{}+{} and {}x{}+{}+{}); expected every part "
                     "used ({}) to cover the same pixels",
                     file.m_name, first_part, part, a.width, a.height, a.x, a.y,
                     s.width, s.height, s.x, s.y, role_name(role));
            m_by_part[size_t(part)].push_back({ci.channel, role, k});
        }
    }
    m_base_part = first_part < 0 ? 0 : first_part;
}

GBuffer GBufferDecoder::make_window(int capacity_rows) const
{
    const OIIO::ImageSpec& base = m_file->m_specs[size_t(m_base_part)];
    GBuffer gb(OIIO::get_roi(base), OIIO::get_roi_full(base), capacity_rows);
    gb.source = m_file->m_name;
    gb.metadata = base.extra_attribs;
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
    GBuffer gb = make_window(m_file->m_specs[size_t(m_base_part)].height);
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

void GBufferDecoder::read_part_rows(GBuffer& gb, int part, int y0, int y1) const
{
    const int width = gb.width();
    const std::vector<Target>& targets = m_by_part[size_t(part)];
    const OIIO::ImageSpec& spec = m_file->m_specs[size_t(part)];
    int chbegin = spec.nchannels, chend = 0;
    for (const Target& t : targets) {
        chbegin = std::min(chbegin, t.channel);
        chend = std::max(chend, t.channel + 1);
    }
    // Native layout of the channel range: per-channel byte offsets.
    std::vector<size_t> offset(size_t(chend - chbegin));
    size_t pixel_bytes = 0;
    for (int c = chbegin; c < chend; ++c) {
        offset[size_t(c - chbegin)] = pixel_bytes;
        pixel_bytes += spec.channelformat(c).size();
    }
    // The roles this part feeds, and where each decodes to: colour roles
    // (and luminance ones) go through a scratch block, converted, then
    // stored or reduced; data roles go straight into their plane.
    struct RoleOut {
        Role role;
        bool staged;
        PixelVector scratch;
    };
    std::vector<RoleOut> outs;
    for (const RoleRequest& request : m_roles)
        for (const Target& t : targets)
            if (t.role == request.role) {
                const Role role = request.role;
                const RolePlane& plane = gb.plane(role);
                const bool staged =
                    plane.channels != role_channel_count(role) || plane.half ||
                    (role_is_color(role) && bool(m_convert));
                outs.push_back({role, staged, {}});
                break;
            }

    // Blocks of 32 rows (two ZIP chunks, which OpenEXR decodes on its own
    // threads); the next block decodes while this one is converted. Tiled
    // files are read in whole tile rows, from the tile row that holds y0.
    const bool tiled = spec.tile_width > 0;
    const int block =
        tiled ? std::max(1, 32 / spec.tile_height) * spec.tile_height : 32;
    const int first =
        tiled ? spec.y + (y0 - spec.y) / spec.tile_height * spec.tile_height
              : y0;
    const int file_end = spec.y + spec.height;
    struct Block {
        int b0 = 0, b1 = 0;
        std::vector<unsigned char, UninitialisedAllocator<unsigned char>> bytes;
        bool ok = true;
        std::string error;
    };
    auto decode_block = [&, this](Block& blk, int b0) {
        blk.b0 = b0;
        blk.b1 = std::min(b0 + block, file_end);
        blk.bytes.resize(pixel_bytes * size_t(width) * size_t(block));
        blk.ok = tiled ? m_file->m_input->read_tiles(
                             part, 0, spec.x, spec.x + spec.width, blk.b0,
                             blk.b1, spec.z, spec.z + 1, chbegin, chend,
                             OIIO::TypeUnknown, blk.bytes.data())
                       : m_file->m_input->read_scanlines(
                             part, 0, blk.b0, blk.b1, 0, chbegin, chend,
                             OIIO::TypeUnknown, blk.bytes.data());
        if (!blk.ok)
            blk.error = m_file->m_input->geterror();
    };
    Block current, next;
    decode_block(current, first);
    while (true) {
        if (!current.ok)
            fail(ErrorKind::Input,
                 "{}: could not decode rows {}..{} of part {}; the file "
                 "is probably truncated or corrupt: {}",
                 m_file->m_name, current.b0, current.b1 - 1, part,
                 current.error.empty() ? "unknown OpenEXR error"
                                       : current.error);
        const bool more = current.b1 < y1;
        std::thread prefetch;
        if (more)
            prefetch = std::thread(decode_block, std::ref(next), current.b1);
        // The rows of this block that were asked for; rows in parallel.
        const int r0 = std::max(current.b0, y0), r1 = std::min(current.b1, y1);
        const unsigned char* block_start =
            current.bytes.data() +
            size_t(r0 - current.b0) * size_t(width) * pixel_bytes;
        for (RoleOut& out : outs)
            if (out.staged)
                out.scratch.resize(size_t(r1 - r0) * size_t(width) *
                                   size_t(role_channel_count(out.role)));
        try {
            // One task per row (the default would keep a 32-row block on
            // one thread).
            const OIIO::paropt per_row(0, OIIO::paropt::SplitDir::Y, 1);
            OIIO::parallel_for(
                r0, r1,
                [&](int64_t y) {
                    const size_t row = size_t(y - r0);
                    const unsigned char* src_row =
                        block_start + row * size_t(width) * pixel_bytes;
                    for (RoleOut& out : outs) {
                        const size_t nch = size_t(role_channel_count(out.role));
                        float* dst =
                            out.staged
                                ? out.scratch.data() + row * size_t(width) * nch
                                : gb.at(out.role, gb.data_window().xbegin,
                                        int(y));
                        for (const Target& t : targets)
                            if (t.role == out.role)
                                decode_channel(
                                    src_row +
                                        offset[size_t(t.channel - chbegin)],
                                    spec.channelformat(t.channel), pixel_bytes,
                                    dst + t.component, nch, size_t(width));
                    }
                },
                per_row);
            for (RoleOut& out : outs)
                if (out.staged && role_is_color(out.role) && m_convert)
                    m_convert(out.role, out.scratch.data(), width, r1 - r0,
                              role_channel_count(out.role));
            OIIO::parallel_for(
                r0, r1,
                [&](int64_t y) {
                    const size_t row = size_t(y - r0);
                    for (RoleOut& out : outs) {
                        if (!out.staged)
                            continue;
                        RolePlane& plane = gb.plane(out.role);
                        const size_t nch = size_t(role_channel_count(out.role));
                        const float* src =
                            out.scratch.data() + row * size_t(width) * nch;
                        const size_t first =
                            size_t(int(y) - gb.rows_begin()) * size_t(width);
                        if (plane.half) {
                            Imath::half* dst =
                                plane.halves.data() + first * nch;
                            for (size_t i = 0; i < size_t(width) * nch; ++i)
                                dst[i] = Imath::half(src[i]);
                        } else if (size_t(plane.channels) == nch) {
                            std::memcpy(gb.at(out.role, gb.data_window().xbegin,
                                              int(y)),
                                        src,
                                        size_t(width) * nch * sizeof(float));
                        } else {
                            float* dst = gb.at(out.role,
                                               gb.data_window().xbegin, int(y));
                            for (size_t i = 0; i < size_t(width); ++i)
                                dst[i] = luminance(src[3 * i], src[3 * i + 1],
                                                   src[3 * i + 2]);
                        }
                    }
                },
                per_row);
        } catch (...) {
            if (prefetch.joinable())
                prefetch.join();
            throw;
        }
        if (!more)
            break;
        prefetch.join();
        std::swap(current, next);
    }
}

} // namespace comicpass
