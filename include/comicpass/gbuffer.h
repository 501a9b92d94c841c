// comicpass: an in-memory G-buffer, one plane per semantic role.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/paramlist.h>

#include <comicpass/renderers.h>
#include <comicpass/roles.h>

namespace comicpass {

/// The pixel rectangle of a spec or ROI, without its channel range, so
/// windows of parts with different channel counts compare equal.
inline OIIO::ROI
pixel_window(const OIIO::ROI& roi)
{
    return OIIO::ROI(roi.xbegin, roi.xend, roi.ybegin, roi.yend, roi.zbegin,
                     roi.zend);
}

/// One role's pixels: `channels` interleaved floats per pixel, rows in
/// data-window order.
struct RolePlane {
    int channels = 0;
    std::vector<float> pixels;
    bool empty() const { return channels == 0; }
};

/// The decoded G-buffer. It holds only the roles the pipeline asked for:
/// a 40-channel render costs memory only for what the passes read.
class GBuffer {
public:
    GBuffer() = default;
    /// An empty G-buffer with the given data and display windows.
    GBuffer(const OIIO::ROI& data_window, const OIIO::ROI& display_window);

    const OIIO::ROI& data_window() const { return m_data_window; }
    const OIIO::ROI& display_window() const { return m_display_window; }
    int width() const { return m_data_window.width(); }
    int height() const { return m_data_window.height(); }
    size_t pixel_count() const { return size_t(width()) * size_t(height()); }

    bool has(Role role) const { return !plane(role).empty(); }
    const RolePlane& plane(Role role) const
    {
        return m_planes[static_cast<int>(role)];
    }
    /// Allocate (zero-filled) and return the plane for `role`.
    RolePlane& allocate(Role role);

    /// Replace a colour plane by its Rec.709 luminance (one channel), for
    /// roles only ever read as intensity: saves two floats per pixel.
    void reduce_to_luminance(Role role);

    /// Pointer to pixel (x, y), in absolute (data window) coordinates.
    const float* at(Role role, int x, int y) const
    {
        const RolePlane& p = plane(role);
        return p.pixels.data()
               + (size_t(y - m_data_window.ybegin) * size_t(width())
                  + size_t(x - m_data_window.xbegin))
                     * size_t(p.channels);
    }

    /// Spaces of the position and normal planes (from the renderer preset).
    Space position_space = Space::World;
    Space normal_space = Space::World;
    /// The input's metadata (camera matrices, renderer attributes ...).
    OIIO::ParamValueList metadata;
    /// Where the buffer came from, for messages: a file name or "<stdin>".
    std::string source;
    /// Frame number (from --frame or the file), for time-varying passes.
    int frame = 1;

private:
    OIIO::ROI m_data_window;
    OIIO::ROI m_display_window;
    std::array<RolePlane, role_count> m_planes;
};

}  // namespace comicpass
