// comicpass: the comic frame under construction.
#include "canvas/canvas.h"

#include <algorithm>

namespace comicpass {

Canvas::Canvas(const Region& data_window, const Region& display_window,
               const std::vector<std::string>& mask_names, bool store_masks,
               int capacity_rows)
    : m_data_window(data_window), m_display_window(display_window),
      m_rows_begin(data_window.ybegin), m_rows_end(data_window.yend),
      m_capacity_rows(capacity_rows > 0
                          ? std::min(capacity_rows, data_window.height())
                          : data_window.height()),
      m_mask_names(mask_names)
{
    // Uninitialised: run_rows() clears each region on the thread that
    // builds it, which is also where its pages are first touched.
    const size_t pixels = size_t(m_capacity_rows) * size_t(data_window.width());
    m_rgba = PixelVector(pixels * 4);
    if (store_masks)
        m_masks.assign(mask_names.size(), PixelVector(pixels));
    if (capacity_rows > 0)
        m_rows_end = m_rows_begin + m_capacity_rows;
}

void Canvas::set_rows(int begin, int end)
{
    m_rows_begin = begin;
    m_rows_end = std::min(end, begin + m_capacity_rows);
    if (m_collect_edges)
        m_edges.set_rows(m_rows_begin, m_rows_end);
}

void Canvas::collect_edges(bool raster_lines)
{
    m_collect_edges = true;
    m_edges.raster_lines = raster_lines;
    m_edges.set_rows(m_rows_begin, m_rows_end);
}

} // namespace comicpass
