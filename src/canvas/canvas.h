// comicpass: the canvas the passes paint, the comic frame under construction.
#pragma once

#include <string>
#include <vector>

#include "canvas/line_edges.h"
#include "util/pixel_memory.h"
#include "util/region.h"

namespace comicpass {

/// The comic frame under construction: premultiplied RGBA floats over the
/// data window, plus one coverage mask per pass. Like GBuffer, it holds
/// either every row or, when streaming, the strip being built.
class Canvas {
public:
    Canvas() = default;
    /// Masks are only stored when `store_masks` (they cost a float per
    /// pixel per pass); mask_names are known either way. Holds every row,
    /// or up to `capacity_rows` (> 0) rows at a time, chosen by set_rows().
    Canvas(const Region& data_window, const Region& display_window,
           const std::vector<std::string>& mask_names, bool store_masks = true,
           int capacity_rows = 0);

    /// Hold rows [begin, end) (at most the capacity); their contents are
    /// unspecified until the scheduler clears them.
    void set_rows(int begin, int end);
    int rows_begin() const { return m_rows_begin; }
    int rows_end() const { return m_rows_end; }

    const Region& data_window() const { return m_data_window; }
    const Region& display_window() const { return m_display_window; }
    int width() const { return m_data_window.width(); }
    int height() const { return m_data_window.height(); }

    float* rgba(int x, int y) { return m_rgba.data() + 4 * offset(x, y); }
    const float* rgba(int x, int y) const
    {
        return m_rgba.data() + 4 * offset(x, y);
    }
    bool has_masks() const { return !m_masks.empty(); }
    float* mask(int index, int x, int y)
    {
        return m_masks[index].data() + offset(x, y);
    }
    /// The rows held, in order; a whole frame's pixels when it holds every
    /// row. Writers convert them in place.
    const PixelVector& rgba_pixels() const { return m_rgba; }
    PixelVector& rgba_pixels() { return m_rgba; }
    const std::vector<std::string>& mask_names() const { return m_mask_names; }
    const PixelVector& mask_pixels(int index) const { return m_masks[index]; }

    /// Keep the outline's edges of the rows held (for strokes), and say
    /// whether its raster lines are painted too.
    void collect_edges(bool raster_lines);
    /// The edges of the rows held, or null when they are not collected.
    LineEdges* edges() { return m_collect_edges ? &m_edges : nullptr; }
    const LineEdges* edges() const
    {
        return m_collect_edges ? &m_edges : nullptr;
    }

private:
    size_t offset(int x, int y) const
    {
        return size_t(y - m_rows_begin) * size_t(width()) +
               size_t(x - m_data_window.xbegin);
    }
    Region m_data_window, m_display_window;
    int m_rows_begin = 0, m_rows_end = 0, m_capacity_rows = 0;
    PixelVector m_rgba;
    std::vector<std::string> m_mask_names;
    std::vector<PixelVector> m_masks;
    bool m_collect_edges = false;
    LineEdges m_edges;
};

} // namespace comicpass
