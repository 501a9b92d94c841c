// comicpass: a frame's survey, decoded in whole chunks and kept until the
// frame's decode reaches them (internal).
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "gbuffer/gbuffer.h"
#include "gbuffer/gbuffer_file.h"
#include "gbuffer/survey.h"
#include "util/pixel_memory.h"

namespace comicpass {

/// The survey's sample rows (GBufferSurvey::sample_rows), each with a row
/// either side, decoded before anything else in bands of whole chunks,
/// side by side. The frame's own decode then copies the bands' rows
/// instead of inflating their chunks again (decode_rows), so a frame is
/// decoded once however it is split, and a band's memory goes as soon as
/// the frame is decoded past it.
class SurveyBands final : public GBufferSurvey {
public:
    /// Decode the bands of the frame `decoder` reads.
    SurveyBands(const GBufferDecoder& decoder, int frame_number);

    const GBuffer& header() const override { return m_header; }
    /// The rows the bands hold, all of them before decode_rows().
    int rows() const;
    /// Only before decode_rows(), which frees the bands it passes.
    void for_each_row(
        const std::function<void(const GBuffer&, int)>& fn) const override;

    /// Rows [y0, y1) into `to`, which holds them: copied from the bands
    /// that hold them, the others decoded. Bands above y1 are freed. Rows
    /// go down the frame from one call to the next.
    void decode_rows(GBuffer& to, int y0, int y1);
    /// The whole frame, when the survey holds every row (a small frame):
    /// its one band, handed over (its memory stays this survey's, which
    /// must outlive it), or an empty G-buffer.
    GBuffer take_whole_frame();

private:
    struct Band {
        GBuffer gb; ///< rows [gb.rows_begin(), gb.rows_end()), whole chunks
        std::vector<int> rows; ///< the sample rows it holds
        size_t memory_end;     ///< where its planes end in the arena
    };
    const GBufferDecoder& m_decoder;
    GBuffer m_header;
    /// Every band's planes, in order: a band's are given back once the
    /// frame's decode has passed it.
    std::optional<PixelArena> m_arena;
    std::vector<Band> m_bands; ///< top to bottom
    size_t m_first_kept = 0;   ///< bands before it are freed
};

} // namespace comicpass
