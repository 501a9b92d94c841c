// comicpass: decode the roles a plan asks for, whole or rows at a time,
// each stored as the plan asks (a part's rows: part_decode.cpp).
#include "gbuffer/gbuffer_file.h"
#include "util/simd4.h"
#include "util/text.h"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include <comicpass/error.h>

namespace comicpass {

GBufferDecoder
GBufferFile::decoder(const AovMapping& mapping,
                     const std::vector<RoleRequest>& roles,
                     const ColorConversion& convert,
                     const std::vector<ExtraChannels>& extras) const
{
    check_flat();
    return GBufferDecoder(*this, mapping, roles, convert, extras);
}

GBufferDecoder::GBufferDecoder(const GBufferFile& file,
                               const AovMapping& mapping,
                               std::vector<RoleRequest> roles,
                               ColorConversion convert,
                               std::vector<ExtraChannels> extras)
    : m_file(&file), m_mapping(&mapping), m_roles(std::move(roles)),
      m_convert(std::move(convert)), m_by_part(file.m_parts.size()),
      m_extras(std::move(extras))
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
    for (const ExtraChannels& e : m_extras) {
        const Region& a = file.m_parts[size_t(m_base_part)].data_window;
        const Region& s = file.m_parts[size_t(e.part)].data_window;
        if (a != s)
            fail(ErrorKind::Input,
                 "{}: part {} has channels to decode beside the frame's but "
                 "covers other pixels ({}x{}+{}+{}, the frame {}x{}+{}+{})",
                 file.m_name, e.part, s.width(), s.height(), s.xbegin, s.ybegin,
                 a.width(), a.height(), a.xbegin, a.ybegin);
    }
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
        RolePlane& plane =
            gb.allocate(role, reduce ? 1 : 0, /*zero_fill=*/false, half);
        std::vector<std::string> names;
        for (int c : (*m_mapping)[role]->channels)
            names.push_back(m_file->m_channels[size_t(c)].name);
        plane.source_channels = text::join(names, ", ");
    }
    for (const ExtraChannels& e : m_extras)
        gb.add_extra(e.plane_channels());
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
        if (decodes_part(part) && y1 > y0)
            read_part_rows(gb, part, y0, y1);
    for (const auto& [role, storage] : m_roles)
        if ((*m_mapping)[role]->integer_ids)
            for (int y = y0; y < y1; ++y)
                round_index_ids(gb.at(role, gb.data_window().xbegin, y),
                                size_t(gb.width()));
}

bool GBufferDecoder::decodes_part(int part) const
{
    return !m_by_part[size_t(part)].empty() ||
           std::any_of(m_extras.begin(), m_extras.end(),
                       [&](const ExtraChannels& e) { return e.part == part; });
}

void round_index_ids(float* ids, size_t n)
{
    // Four at a time, without nearbyint() (a library call a value: x86-64's
    // SSE2 has no rounding instruction): below 2^23, adding and taking
    // away 2^23 rounds to the nearest whole number, halves to even, as
    // nearbyint() does in the default rounding mode; from 2^23 up (and NaN,
    // infinity) a float is whole already. The sign is put back bit for
    // bit, so -0.3 gives -0 as nearbyint() does.
    using OIIO::simd::bitcast_to_float;
    using OIIO::simd::bitcast_to_int;
    using OIIO::simd::vint4;
    const vfloat4 two_to_23(8388608.0f), tolerance(index_id_tolerance),
        unknown(std::numeric_limits<float>::quiet_NaN());
    const vint4 sign_bit(int(0x80000000u));
    const auto round4 = [&](const vfloat4& x) {
        const vfloat4 magnitude = OIIO::simd::abs(x);
        const vfloat4 rounded =
            OIIO::simd::select(magnitude < two_to_23,
                               (magnitude + two_to_23) - two_to_23, magnitude);
        const vfloat4 whole = bitcast_to_float(bitcast_to_int(rounded) |
                                               (bitcast_to_int(x) & sign_bit));
        return OIIO::simd::select(OIIO::simd::abs(x - whole) <= tolerance,
                                  whole, unknown);
    };
    size_t i = 0;
    for (; i + 4 <= n; i += 4)
        round4(vfloat4(ids + i)).store(ids + i);
    if (i < n) {
        float rest[4] = {};
        std::copy_n(ids + i, n - i, rest);
        const vfloat4 done = round4(vfloat4(rest));
        for (size_t k = 0; i + k < n; ++k)
            ids[i + k] = done[int(k)];
    }
}

} // namespace comicpass
