// comicpass: the in-memory G-buffer.
#include <comicpass/gbuffer.h>

namespace comicpass {

GBuffer::GBuffer(const OIIO::ROI& data_window, const OIIO::ROI& display_window)
    : m_data_window(pixel_window(data_window))
    , m_display_window(pixel_window(display_window))
{
}

RolePlane&
GBuffer::allocate(Role role)
{
    RolePlane& p = m_planes[static_cast<int>(role)];
    p.channels = role_channel_count(role);
    p.pixels.assign(pixel_count() * size_t(p.channels), 0.0f);
    return p;
}

}  // namespace comicpass
