// comicpass: an in-memory G-buffer, one plane per semantic role.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Imath/half.h>
#include <glm/gtc/type_ptr.hpp>
#include <glm/vec3.hpp>

#include <comicpass/roles.h>

#include "exr/part_header.h"
#include "gbuffer/renderer_presets.h"
#include "util/pixel_memory.h"
#include "util/region.h"

namespace comicpass {

/// Depth at or beyond this is the background (Blender writes 1e10).
constexpr float background_depth = 1e9f;

/// A depth that holds no geometry: at infinity, or 0, which some renderers
/// write for empty pixels.
inline bool is_background_depth(float z)
{
    return !(z > 0.0f && z < background_depth); // NaN included
}

/// How a role's pixels are stored. When several passes read a role, the
/// plan keeps the most precise storage any of them asks for.
enum class Storage {
    Luminance, ///< one channel of Rec.709 luminance (light read as intensity)
    Half,      ///< half floats, read through GBuffer::vec3 (11 bits suffice)
    Float,     ///< floats, as decoded
};

/// A role to decode, and how to store it.
struct RoleRequest {
    Role role;
    Storage storage = Storage::Float;
};

/// One role a pass or stage reads.
struct RoleUse {
    Role role;
    Storage storage = Storage::Float;
    bool required = true; ///< false: used when the file has it
};

/// One role's pixels: `channels` interleaved values per pixel, rows in
/// data-window order; floats, or halves for roles whose precision needs no
/// more (albedo, normals), at half the memory.
struct RolePlane {
    int channels = 0;
    bool half = false;
    PixelVector pixels; ///< when !half
    HalfVector halves;  ///< when half
    /// The file's channels it was decoded from ("ViewLayer.IndexOB.X"),
    /// for messages.
    std::string source_channels;
    bool empty() const { return channels == 0; }
};

/// The decoded G-buffer. It holds only the roles the plan asked for:
/// a 40-channel render costs memory only for what the passes read.
///
/// It holds either every row of the data window, or, when a large frame is
/// streamed, a window of rows that slides down the frame (rows_begin() to
/// rows_end()). Coordinates are always absolute; passes read only rows
/// their halo allows around the region they run on.
class GBuffer {
public:
    GBuffer() = default;
    /// An empty G-buffer with the given data and display windows, holding
    /// every row.
    GBuffer(const Region& data_window, const Region& display_window);
    /// One that will hold up to `capacity_rows` rows at a time, starting
    /// with none (rows_begin() == rows_end() == the data window's top).
    GBuffer(const Region& data_window, const Region& display_window,
            int capacity_rows);

    const Region& data_window() const { return m_data_window; }
    const Region& display_window() const { return m_display_window; }
    int width() const { return m_data_window.width(); }
    int height() const { return m_data_window.height(); }
    size_t pixel_count() const { return size_t(width()) * size_t(height()); }

    bool has(Role role) const { return !plane(role).empty(); }
    const RolePlane& plane(Role role) const
    {
        return m_planes[static_cast<int>(role)];
    }
    RolePlane& plane(Role role) { return m_planes[static_cast<int>(role)]; }
    /// The rows held, [rows_begin(), rows_end()).
    int rows_begin() const { return m_rows_begin; }
    int rows_end() const { return m_rows_end; }
    int capacity_rows() const { return m_capacity_rows; }

    /// Allocate and return the plane for `role`, with the role's channel
    /// count or `channels` (1 for light kept as luminance); zero-filled
    /// unless the caller is about to write every pixel.
    RolePlane& allocate(Role role, int channels = 0, bool zero_fill = true,
                        bool half = false);

    /// Move the window to rows [begin, end), keeping the rows it shares
    /// with the old window. Returns the first row that holds no data yet
    /// (rows from there to `end` must be decoded). Windows only move down.
    int slide_rows(int begin, int end);
    /// Hold rows [begin, end), copying those `previous` holds (a window of
    /// the same frame, planes and capacity, higher up or level) rather
    /// than keeping this one's own: the next strip's window is filled
    /// while the passes still read `previous`. Returns the first row that
    /// holds no data yet.
    int hold_rows_from(const GBuffer& previous, int begin, int end);
    /// The bytes of one row of every plane and extra.
    size_t bytes_per_row() const;
    /// Copy rows [y0, y1), which both hold, from `from` (a G-buffer of the
    /// same frame and planes): every plane, and the extras `from` has.
    void copy_rows_from(const GBuffer& from, int y0, int y1);
    /// Rows above `end` are read no more: their memory goes back to the
    /// system (release_pixel_memory), so a frame held whole takes memory
    /// only for the rows between decode and paint.
    void release_rows_above(int end);

    /// A three-channel role at (x, y), float or half.
    glm::vec3 vec3(Role role, int x, int y) const
    {
        const RolePlane& p = plane(role);
        if (!p.half)
            return glm::make_vec3(at(role, x, y));
        const Imath::half* h = p.halves.data() + offset(x, y) * 3;
        return {float(h[0]), float(h[1]), float(h[2])};
    }

    /// A half-stored role's values at (x, y).
    const Imath::half* half_at(Role role, int x, int y) const
    {
        const RolePlane& p = plane(role);
        return p.halves.data() + offset(x, y) * size_t(p.channels);
    }
    Imath::half* half_at(Role role, int x, int y)
    {
        return const_cast<Imath::half*>(
            std::as_const(*this).half_at(role, x, y));
    }
    /// Pointer to pixel (x, y) of a float plane, in absolute (data window)
    /// coordinates.
    const float* at(Role role, int x, int y) const
    {
        const RolePlane& p = plane(role);
        return p.pixels.data() + offset(x, y) * size_t(p.channels);
    }
    float* at(Role role, int x, int y)
    {
        return const_cast<float*>(std::as_const(*this).at(role, x, y));
    }

    /// Float channels decoded beside the roles, unconverted and bit for
    /// bit (an object look's Cryptomatte ranks, for its coverage): plane
    /// `index` holds `channels` values per pixel, over the same rows.
    size_t add_extra(int channels);
    size_t extra_count() const { return m_extra.size(); }
    int extra_channels(size_t index) const { return m_extra[index].channels; }
    const float* extra_at(size_t index, int x, int y) const
    {
        const RolePlane& p = m_extra[index];
        return p.pixels.data() + offset(x, y) * size_t(p.channels);
    }
    float* extra_at(size_t index, int x, int y)
    {
        return const_cast<float*>(std::as_const(*this).extra_at(index, x, y));
    }

    /// Spaces of the position and normal planes (from the renderer preset).
    Space position_space = Space::World;
    Space normal_space = Space::World;
    /// The input's metadata (camera matrices, renderer attributes ...).
    Metadata metadata;
    /// Where the buffer came from, for messages: a file name or "<stdin>".
    std::string source;
    /// Frame number (from --frame or the file), for time-varying passes.
    int frame_number = 1;

private:
    size_t offset(int x, int y) const
    {
        return size_t(y - m_rows_begin) * size_t(width()) +
               size_t(x - m_data_window.xbegin);
    }

    Region m_data_window;
    Region m_display_window;
    int m_rows_begin = 0, m_rows_end = 0, m_capacity_rows = 0;
    std::array<RolePlane, role_count> m_planes;
    std::vector<RolePlane> m_extra;
};

} // namespace comicpass
