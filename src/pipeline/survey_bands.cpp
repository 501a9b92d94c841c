// comicpass: a frame's survey, decoded in whole chunks and kept until the
// frame's decode reaches them.
#include "pipeline/survey_bands.h"

#include <algorithm>

#include "util/parallel.h"

namespace comicpass {

SurveyBands::SurveyBands(const GBufferDecoder& decoder, int frame_number)
    : m_decoder(decoder), m_header(decoder.make_window(0))
{
    m_header.frame_number = frame_number;
    const Region& dw = m_header.data_window();
    const int chunk = decoder.rows_per_chunk();
    // A chunk's edges, from the data window's top.
    const auto chunk_edge = [&](int y, int round_up) {
        const int offset = y - dw.ybegin;
        return std::clamp(dw.ybegin + (offset + (round_up ? chunk - 1 : 0)) /
                                          chunk * chunk,
                          dw.ybegin, dw.yend);
    };
    const std::vector<int> rows = sample_rows(dw);
    std::vector<std::pair<int, int>> ranges;
    std::vector<std::vector<int>> rows_of;
    for (const int y : rows) {
        const int b0 = chunk_edge(std::max(dw.ybegin, y - 1), 0);
        const int b1 = chunk_edge(std::min(dw.yend, y + 2), 1);
        if (!ranges.empty() && b0 <= ranges.back().second) {
            ranges.back().second = std::max(ranges.back().second, b1);
            rows_of.back().push_back(y);
        } else {
            ranges.emplace_back(b0, b1);
            rows_of.push_back({y});
        }
    }
    // Room for every band first: a GBuffer is copied, planes and all, when
    // the vector grows (its metadata's move may throw).
    m_bands.reserve(ranges.size());
    size_t rows_in_bands = 0;
    for (const auto& [b0, b1] : ranges)
        rows_in_bands += size_t(b1 - b0);
    // With room for each plane's alignment.
    m_arena.emplace(rows_in_bands * m_header.bytes_per_row() +
                    ranges.size() * 64 * (role_count + 8));
    for (size_t i = 0; i < ranges.size(); ++i) {
        // The band's planes only: whatever the decode allocates is not
        // the arena's.
        const PixelArena::Use use(*m_arena);
        Band band{decoder.make_window(ranges[i].second - ranges[i].first),
                  std::move(rows_of[i]), 0};
        band.memory_end = m_arena->used();
        band.gb.slide_rows(ranges[i].first, ranges[i].second);
        band.gb.frame_number = frame_number;
        m_bands.push_back(std::move(band));
    }
    // A band is a chunk or two: side by side, or one thread inflates them
    // all while the others wait.
    parallel_for(0, int64_t(m_bands.size()), [&](int64_t b) {
        GBuffer& gb = m_bands[size_t(b)].gb;
        m_decoder.read_rows(gb, gb.rows_begin(), gb.rows_end());
    });
}

int SurveyBands::rows() const
{
    int rows = 0;
    for (size_t b = m_first_kept; b < m_bands.size(); ++b)
        rows += m_bands[b].gb.rows_end() - m_bands[b].gb.rows_begin();
    return rows;
}

void SurveyBands::for_each_row(
    const std::function<void(const GBuffer&, int)>& fn) const
{
    for (const Band& band : m_bands)
        for (int y : band.rows)
            fn(band.gb, y);
}

void SurveyBands::decode_rows(GBuffer& to, int y0, int y1)
{
    for (int y = y0; y < y1;) {
        // The first band not wholly above y (bands above are freed).
        size_t b = m_first_kept;
        while (b < m_bands.size() && m_bands[b].gb.rows_end() <= y)
            ++b;
        const Band* band = b < m_bands.size() ? &m_bands[b] : nullptr;
        if (band && band->gb.rows_begin() <= y) {
            const int end = std::min(y1, band->gb.rows_end());
            to.copy_rows_from(band->gb, y, end);
            y = end;
            continue;
        }
        const int end = band ? std::min(y1, band->gb.rows_begin()) : y1;
        m_decoder.read_rows(to, y, end);
        y = end;
    }
    // A band's memory back to the system as the frame's decode passes it.
    while (m_first_kept < m_bands.size() &&
           m_bands[m_first_kept].gb.rows_end() <= y1) {
        Band& band = m_bands[m_first_kept++];
        band.gb = GBuffer();
        // From the arena's start: the pages a band shares with the next
        // go with the next.
        release_pixel_memory(m_arena->begin(),
                             m_arena->begin() + band.memory_end,
                             m_arena->size());
    }
}

GBuffer SurveyBands::take_whole_frame()
{
    const Region& dw = m_header.data_window();
    if (m_bands.size() != 1 || m_bands[0].gb.rows_begin() != dw.ybegin ||
        m_bands[0].gb.rows_end() != dw.yend)
        return GBuffer();
    m_first_kept = 1;
    return std::move(m_bands[0].gb);
}

} // namespace comicpass
