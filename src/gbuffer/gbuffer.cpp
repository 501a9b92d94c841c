// comicpass: the in-memory G-buffer.
#include "gbuffer/gbuffer.h"

#include <algorithm>
#include <cstring>
#include <utility>

namespace comicpass {

GBuffer::GBuffer(const Region& data_window, const Region& display_window)
    : m_data_window(data_window), m_display_window(display_window),
      m_rows_begin(data_window.ybegin), m_rows_end(data_window.yend),
      m_capacity_rows(data_window.height())
{
}

GBuffer::GBuffer(const Region& data_window, const Region& display_window,
                 int capacity_rows)
    : m_data_window(data_window), m_display_window(display_window),
      m_rows_begin(data_window.ybegin), m_rows_end(data_window.ybegin),
      m_capacity_rows(std::clamp(capacity_rows, 0, data_window.height()))
{
}

RolePlane& GBuffer::allocate(Role role, int channels, bool zero_fill, bool half)
{
    RolePlane& p = m_planes[static_cast<int>(role)];
    p.channels = channels > 0 ? channels : role_channel_count(role);
    p.half = half;
    const size_t n =
        size_t(m_capacity_rows) * size_t(width()) * size_t(p.channels);
    p.pixels.clear();
    p.halves.clear();
    if (half)
        p.halves = zero_fill ? HalfVector(n, Imath::half(0.0f)) : HalfVector(n);
    else
        p.pixels = zero_fill ? PixelVector(n, 0.0f) : PixelVector(n);
    return p;
}

size_t GBuffer::add_extra(int channels)
{
    RolePlane p;
    p.channels = channels;
    p.pixels = PixelVector(size_t(m_capacity_rows) * size_t(width()) *
                           size_t(channels));
    m_extra.push_back(std::move(p));
    return m_extra.size() - 1;
}

namespace {

size_t row_bytes(const RolePlane& p, int width)
{
    return size_t(width) * size_t(p.channels) *
           (p.half ? sizeof(Imath::half) : sizeof(float));
}

const unsigned char* bytes_of(const RolePlane& p)
{
    return p.half ? reinterpret_cast<const unsigned char*>(p.halves.data())
                  : reinterpret_cast<const unsigned char*>(p.pixels.data());
}

unsigned char* bytes_of(RolePlane& p)
{
    return const_cast<unsigned char*>(bytes_of(std::as_const(p)));
}

} // namespace

int GBuffer::slide_rows(int begin, int end)
{
    begin = std::max(begin, m_rows_begin);
    end = std::clamp(end, begin,
                     std::min(m_data_window.yend, begin + m_capacity_rows));
    const int keep_begin = std::max(begin, m_rows_begin);
    const int keep_end = std::min(end, m_rows_end);
    const auto slide = [&](RolePlane& p) {
        const size_t row = row_bytes(p, width());
        unsigned char* data = bytes_of(p);
        std::memmove(data, data + size_t(keep_begin - m_rows_begin) * row,
                     size_t(keep_end - keep_begin) * row);
    };
    if (keep_end > keep_begin && keep_begin > m_rows_begin) {
        for (RolePlane& p : m_planes)
            if (!p.empty())
                slide(p);
        for (RolePlane& p : m_extra)
            slide(p);
    }
    m_rows_begin = begin;
    m_rows_end = end;
    return std::max(begin, keep_end);
}

int GBuffer::hold_rows_from(const GBuffer& previous, int begin, int end)
{
    begin = std::max(begin, previous.m_rows_begin);
    end = std::clamp(end, begin,
                     std::min(m_data_window.yend, begin + m_capacity_rows));
    m_rows_begin = begin;
    m_rows_end = end;
    const int keep_end = std::min(end, previous.m_rows_end);
    if (keep_end > begin)
        copy_rows_from(previous, begin, keep_end);
    return std::max(begin, keep_end);
}

size_t GBuffer::bytes_per_row() const
{
    size_t bytes = 0;
    for (const RolePlane& p : m_planes)
        if (!p.empty())
            bytes += row_bytes(p, width());
    for (const RolePlane& p : m_extra)
        bytes += row_bytes(p, width());
    return bytes;
}

void GBuffer::copy_rows_from(const GBuffer& from, int y0, int y1)
{
    const auto copy = [&](RolePlane& to, const RolePlane& source) {
        const size_t row = row_bytes(to, width());
        std::memcpy(bytes_of(to) + size_t(y0 - m_rows_begin) * row,
                    bytes_of(source) + size_t(y0 - from.m_rows_begin) * row,
                    size_t(y1 - y0) * row);
    };
    for (size_t i = 0; i < m_planes.size(); ++i)
        if (!m_planes[i].empty())
            copy(m_planes[i], from.m_planes[i]);
    for (size_t i = 0; i < std::min(m_extra.size(), from.m_extra.size()); ++i)
        copy(m_extra[i], from.m_extra[i]);
}

void GBuffer::release_rows_above(int end)
{
    // From the top each time: the pages a release left at its end are
    // wholly inside the next, and released pages cost nothing again.
    const int from = m_rows_begin;
    end = std::min(end, m_rows_end);
    if (end <= from)
        return;
    const auto release = [&](RolePlane& p) {
        const size_t row = row_bytes(p, width());
        unsigned char* data = bytes_of(p);
        release_pixel_memory(data + size_t(from - m_rows_begin) * row,
                             data + size_t(end - m_rows_begin) * row,
                             size_t(m_capacity_rows) * row);
    };
    for (RolePlane& p : m_planes)
        if (!p.empty())
            release(p);
    for (RolePlane& p : m_extra)
        release(p);
}

} // namespace comicpass
