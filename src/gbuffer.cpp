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

void
GBuffer::reduce_to_luminance(Role role)
{
    RolePlane& p = m_planes[static_cast<int>(role)];
    if (p.channels != 3)
        return;
    std::vector<float> lum(pixel_count());
    for (size_t i = 0; i < lum.size(); ++i)
        lum[i] = 0.2126f * p.pixels[3 * i] + 0.7152f * p.pixels[3 * i + 1]
                 + 0.0722f * p.pixels[3 * i + 2];
    p.pixels = std::move(lum);
    p.channels = 1;
}

}  // namespace comicpass
