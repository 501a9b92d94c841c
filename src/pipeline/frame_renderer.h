// comicpass: one frame in progress (internal): its decoder, its G-buffer
// (every row, or a window sliding down the frame) and the passes prepared
// for it, the run's plan and one per combination of object looks.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <comicpass/color.h>
#include <comicpass/plan.h>
#include <comicpass/render.h>

#include "canvas/canvas.h"
#include "denoise/light_denoise.h"
#include "gbuffer/gbuffer_file.h"
#include "pipeline/object_look_mix.h"
#include "pipeline/paper.h"
#include "pipeline/prepared_passes.h"
#include "pipeline/survey_bands.h"

namespace comicpass {

// The run's settings with the plan for one file's frame height: pixel
// sizes are given for size.reference_height lines, so a frame of another
// height has a plan of its own, made once a run (Plan::for_frame_height).
class SizedForFrame {
public:
    SizedForFrame(const RenderSettings& run, const GBufferFile& file)
        : m_settings(run)
    {
        if (!run.params)
            return; // a plan built without a ParamSet: as given
        const Plan::Sized sized =
            run.plan->for_frame_height(file.part(0).display_window.height());
        // Object looks resolve their parameters on these, so they scale
        // too, whatever the run's plan needs.
        m_settings.params = sized.params;
        m_settings.plan = sized.plan;
    }

    const RenderSettings& settings() const { return m_settings; }

private:
    RenderSettings m_settings;
};

// One frame in progress: its decoder, the G-buffer (every row, or a window
// sliding down the frame) and the passes prepared for it: the run's plan,
// and one per combination of object looks the frame has.
class FrameRenderer {
public:
    FrameRenderer(const GBufferFile& file, const RenderSettings& settings,
                  const ColorManagement& color, int frame_number);

    bool streamed() const { return m_streamed; }
    int strip_rows() const { return m_strip_rows; }
    const GBuffer& gbuffer() const { return m_gbuffer; }
    const AovMapping& mapping() const { return m_mapping; }
    double decode_seconds() const { return m_decode_seconds; }

    // The run's plan, then the object looks'.
    std::vector<const Plan*> plans() const;

    // Decode (whole) or survey (streamed) the frame and prepare the passes
    // and the paper (`output_has_alpha`: the format keeps transparency).
    void start(bool masks, bool output_has_alpha);
    // What the frame shows where no surface is (after start()).
    const PreparedPaper& paper() const { return m_paper; }

    // Make the G-buffer hold rows [s0, s1) and the halo around them.
    void hold_rows(int s0, int s1);

    // Paint the rows `frame` holds: the run's look, then each object look
    // where its objects are, mixed in by their coverage. Streamed, with
    // rows [frame.rows_end(), next_end) to come: the window for them is
    // filled meanwhile, and held from then on (as by hold_rows()).
    void run_rows(Canvas& frame, int threads, int next_end = 0);

    // Seconds per pass of the run's look, and of the object looks in all.
    std::vector<std::pair<std::string, double>> timings() const;

private:
    void prepare(const GBufferSurvey& survey, bool masks,
                 bool output_has_alpha);
    // Paint the object looks and mix them into `frame` by their coverage.
    void mix_looks(Canvas& frame, int threads);
    // Decode the whole frame's rows down to `end` that are not decoded
    // yet, and smooth their light.
    void decode_whole_through(int end);
    // Make `window` hold rows [s0, s1) and the halo around them: the rows
    // `previous` (the window before it) holds copied, the rest decoded,
    // its light smoothed.
    void fill_window(GBuffer& window, const GBuffer* previous, int s0, int s1);
    // Smooth the light of the window's rows that have all their raw
    // neighbours (rows to `decoded_end` hold data) and were not smoothed
    // yet.
    void smooth_light(GBuffer& window, int decoded_end);
    // run_rows()'s painting, on the held window.
    void paint(Canvas& frame, int threads);

    const GBufferFile& m_file;
    const RenderSettings& m_settings;
    const ColorManagement& m_color;
    const AovMapping m_mapping;
    const ObjectLookMix m_mix;
    const std::vector<RoleRequest> m_roles;
    GBufferDecoder m_decoder;
    const int m_frame_number;
    const int m_strip_rows;
    bool m_streamed = false;
    int m_halo = 0;
    /// The survey's rows, decoded first and copied into the frame's as
    /// its decode reaches them (before the G-buffer, which may hold the
    /// survey's memory: SurveyBands::take_whole_frame()).
    std::optional<SurveyBands> m_survey;
    GBuffer m_gbuffer;
    GBuffer m_next;        ///< streamed: the next strip's window, being filled
    int m_decoded_end = 0; ///< whole: rows above it are decoded
    std::vector<PreparedPasses> m_passes; // the run's plan first
    PreparedPaper m_paper;
    std::vector<Canvas> m_look_frames; // one per object look combination
    std::vector<std::vector<int>> m_mask_of_look; // run's mask -> look's
    std::vector<PixelVector> m_weights;
    double m_decode_seconds = 0;
    LightDenoise m_denoise;
    int m_smoothed_end = 0; ///< rows above it hold smoothed light
    double m_denoise_seconds = 0;
};

} // namespace comicpass
