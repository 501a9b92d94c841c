// comicpass: the part of a frame a pass may look at before it runs.
#pragma once

#include <functional>
#include <vector>

#include "gbuffer/gbuffer.h"

namespace comicpass {

/// What Pass::prepare() may read of the whole frame: its windows,
/// metadata, frame number and roles, and the pixels of a fixed sample of
/// rows. The sample depends only on the data window, so a pass prepares
/// identically whether the frame was decoded whole or is being streamed
/// in strips (where a survey costs a decode of just those rows).
class GBufferSurvey {
public:
    virtual ~GBufferSurvey() = default;

    /// Windows, metadata, frame number and which roles exist. Its pixels
    /// are not to be read: it may hold no rows at all.
    virtual const GBuffer& header() const = 0;

    /// Call fn(gb, y) for each sample row y, top to bottom, where gb
    /// holds rows y-1 to y+1 (those inside the data window).
    virtual void
    for_each_row(const std::function<void(const GBuffer&, int)>& fn) const = 0;

    /// A frame of up to this many rows is surveyed whole.
    static constexpr int whole_frame_rows = 256;
    /// The sample rows of a data window: every row of a small frame, else
    /// about 34 rows spread evenly, two in each of about 17 16-row chunks so
    /// a streamed survey decodes as few chunks as possible.
    static std::vector<int> sample_rows(const Region& data_window);
};

/// The survey of a fully decoded G-buffer.
class WholeGBufferSurvey final : public GBufferSurvey {
public:
    explicit WholeGBufferSurvey(const GBuffer& gb) : m_gb(gb) {}
    const GBuffer& header() const override { return m_gb; }
    void for_each_row(
        const std::function<void(const GBuffer&, int)>& fn) const override
    {
        for (int y : sample_rows(m_gb.data_window()))
            fn(m_gb, y);
    }

private:
    const GBuffer& m_gb;
};

} // namespace comicpass
