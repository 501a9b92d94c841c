// comicpass: one frame in progress: decoded whole or surveyed and
// streamed, its passes and object looks run strip by strip.
#include "pipeline/frame_renderer.h"

#include <algorithm>
#include <cstdio>
#include <functional>

#include <comicpass/error.h>

#include "passes/common/lighting.h"
#include "pipeline/input_description.h"
#include "pipeline/survey_bands.h"
#include "util/parallel.h"
#include "util/stopwatch.h"

namespace comicpass {

namespace {

// MemAvailable from /proc/meminfo, or 0 when unknown.
uint64_t available_memory()
{
    FILE* f = std::fopen("/proc/meminfo", "r");
    if (!f)
        return 0;
    char line[256];
    uint64_t kb = 0;
    while (std::fgets(line, sizeof(line), f))
        if (std::sscanf(line, "MemAvailable: %lu kB", &kb) == 1)
            break;
    std::fclose(f);
    return kb * 1024;
}

// Bytes per pixel row of G-buffer (its roles and extra channels), frame
// and masks (at most: floats).
uint64_t row_bytes(const GBufferFile& file,
                   const std::vector<RoleRequest>& roles,
                   const std::vector<ExtraChannels>& extras, size_t passes)
{
    uint64_t floats = 4 + passes; // the frame and its masks
    for (const RoleRequest& r : roles)
        floats += uint64_t(role_channel_count(r.role));
    for (const ExtraChannels& e : extras)
        floats += uint64_t(e.plane_channels());
    return uint64_t(file.part(0).width()) * floats * sizeof(float);
}

// Refuse politely, before allocating, a frame that cannot fit.
void check_memory(const GBufferFile& file, uint64_t need)
{
    const uint64_t have = available_memory();
    const PartHeader& part = file.part(0);
    if (have && need > have)
        fail(ErrorKind::Input,
             "{}: a {}x{} frame needs about {:.1f} GiB to process, but only "
             "{:.1f} GiB of memory is available",
             file.name(), part.width(), part.height(), double(need) / (1 << 30),
             double(have) / (1 << 30));
}

int round_up(int n, int multiple)
{
    return (n + multiple - 1) / multiple * multiple;
}

// The roles every plan decodes, each once, in the most precise storage any
// of them asks for.
std::vector<RoleRequest> roles_of_plans(const std::vector<const Plan*>& plans,
                                        const GBufferFile& file,
                                        const AovMapping& mapping)
{
    std::vector<RoleRequest> roles;
    for (const Plan* plan : plans)
        for (const RoleRequest& r :
             plan->roles_to_decode(file.name(), file.channels(), mapping)) {
            auto same = std::find_if(
                roles.begin(), roles.end(),
                [&](const RoleRequest& known) { return known.role == r.role; });
            if (same == roles.end())
                roles.push_back(r);
            else
                same->storage = std::max(same->storage, r.storage);
        }
    return roles;
}

// light.denoise of the run's look (object looks share its smoothed light).
float denoise_strength(const RenderSettings& settings)
{
    if (settings.params)
        return light_table().resolve(*settings.params).denoise;
    return light_table().resolve(ParamSet(all_param_defs())).denoise;
}

} // namespace

FrameRenderer::FrameRenderer(const GBufferFile& file,
                             const RenderSettings& settings,
                             const ColorManagement& color, int frame_number)
    : m_file(file), m_settings(settings), m_color(color),
      m_mapping(file.map_aovs(settings.mapping)),
      m_mix(settings.object_looks.empty()
                ? ObjectLookMix()
                : ObjectLookMix(file, m_mapping, settings.object_looks,
                                *settings.plan, *settings.params,
                                *settings.warnings)),
      m_roles(roles_of_plans(plans(), file, m_mapping)),
      m_decoder(
          file.decoder(m_mapping, m_roles,
                       color.input_converter(
                           declared_colorspace(file, color, *settings.warnings),
                           settings.threads),
                       m_mix.matte_channels())),
      m_frame_number(frame_number),
      m_strip_rows(round_up(std::max(16, settings.strip_rows), 16))
{
    for (const std::string& warning : m_mapping.warnings)
        settings.warnings->warn(file.name(), warning);
    m_streamed = use_strips(settings, file.part(0).data_window.height());
}

std::vector<const Plan*> FrameRenderer::plans() const
{
    std::vector<const Plan*> all = {m_settings.plan};
    for (size_t v = 0; v < m_mix.size(); ++v)
        all.push_back(&m_mix.plan(v));
    return all;
}

void FrameRenderer::start(bool masks, bool output_has_alpha)
{
    size_t passes = 0;
    for (const Plan* plan : plans())
        passes += plan->size();
    const uint64_t bytes_per_row =
        row_bytes(m_file, m_roles, m_mix.matte_channels(), passes);
    if (!m_streamed)
        check_memory(m_file, bytes_per_row * uint64_t(m_file.part(0).height()));
    const auto survey_start = Clock::now();
    m_survey.emplace(m_decoder, m_frame_number);
    m_decode_seconds += seconds_since(survey_start);
    prepare(*m_survey, masks, output_has_alpha);
    const GBuffer& header = m_survey->header();
    int halo = 0;
    for (const Plan* plan : plans())
        halo = std::max(
            halo, plan->halo_rows([&](Role role) { return header.has(role); }));
    // The light's smoothing reads its own reach around every row the
    // passes read.
    if (m_denoise.on())
        halo += LightDenoise::reach;
    // On 16-row EXR chunks, so no chunk is decoded twice.
    m_halo = round_up(halo, 16);
    const Region& dw = header.data_window();
    if (!m_streamed) {
        // Every row, decoded strip by strip ahead of the passes; the
        // memory of rows behind them goes back (run_rows()). A small
        // frame's survey has decoded it already.
        m_gbuffer = m_survey->take_whole_frame();
        const bool surveyed_whole = m_gbuffer.capacity_rows() > 0;
        m_decoded_end = surveyed_whole ? dw.yend : dw.ybegin;
        if (!surveyed_whole) {
            m_gbuffer = m_decoder.make_window(dw.height());
            m_gbuffer.slide_rows(dw.ybegin, dw.yend);
        }
    } else {
        // Strips of rows, each with the rows the passes read around it:
        // the memory is two windows of rows (the one painted, the next
        // being filled) and the survey's rows until the strips reach
        // them, whatever the frame's size.
        const int window_rows = m_strip_rows + 2 * m_halo;
        check_memory(m_file, bytes_per_row *
                                 uint64_t(2 * window_rows + m_survey->rows()));
        m_gbuffer = m_decoder.make_window(window_rows);
        m_next = m_decoder.make_window(window_rows);
        m_next.frame_number = m_frame_number;
        if (m_denoise.on())
            m_denoise.attach(m_next);
    }
    m_gbuffer.frame_number = m_frame_number;
    if (m_denoise.on())
        m_denoise.attach(m_gbuffer);
    if (m_decoded_end == dw.yend && m_denoise.on()) {
        m_denoise.keep_raw(m_gbuffer, dw.ybegin, dw.yend);
        smooth_light(m_gbuffer, dw.yend);
    }
}

void FrameRenderer::hold_rows(int s0, int s1)
{
    if (m_streamed)
        fill_window(m_gbuffer, nullptr, s0, s1);
    else
        decode_whole_through(s1 + m_halo);
}

void FrameRenderer::decode_whole_through(int end)
{
    end = std::min(end, m_gbuffer.data_window().yend);
    if (end <= m_decoded_end)
        return;
    const auto start = Clock::now();
    m_survey->decode_rows(m_gbuffer, m_decoded_end, end);
    m_decode_seconds += seconds_since(start);
    if (m_denoise.on()) {
        m_denoise.keep_raw(m_gbuffer, m_decoded_end, end);
        smooth_light(m_gbuffer, end);
    }
    m_decoded_end = end;
}

void FrameRenderer::fill_window(GBuffer& window, const GBuffer* previous,
                                int s0, int s1)
{
    const Region& dw = window.data_window();
    const auto start = Clock::now();
    const int begin = std::max(dw.ybegin, s0 - m_halo),
              end = std::min(dw.yend, s1 + m_halo);
    const int first_new = previous
                              ? window.hold_rows_from(*previous, begin, end)
                              : window.slide_rows(begin, end);
    m_survey->decode_rows(window, first_new, end);
    m_decode_seconds += seconds_since(start);
    if (m_denoise.on()) {
        m_denoise.keep_raw(window, first_new, end);
        smooth_light(window, window.rows_end());
    }
}

void FrameRenderer::smooth_light(GBuffer& window, int decoded_end)
{
    const Region& dw = window.data_window();
    const int begin = std::max(m_smoothed_end,
                               window.rows_begin() == dw.ybegin
                                   ? dw.ybegin
                                   : window.rows_begin() + LightDenoise::reach);
    const int end =
        decoded_end == dw.yend ? dw.yend : decoded_end - LightDenoise::reach;
    if (end <= begin)
        return;
    const auto start = Clock::now();
    m_denoise.smooth(window, begin, end, m_settings.threads);
    m_smoothed_end = end;
    m_denoise_seconds += seconds_since(start);
}

void FrameRenderer::run_rows(Canvas& frame, int threads, int next_end)
{
    if (next_end <= frame.rows_end()) {
        paint(frame, threads);
        return;
    }
    // The next strip's rows are decoded and smoothed beside the passes,
    // which read only rows already there: the decode's waits on the file
    // and its serial ends fill with painting.
    BackgroundTask next(
        [&] {
            if (m_streamed)
                fill_window(m_next, &m_gbuffer, frame.rows_end(), next_end);
            else
                decode_whole_through(next_end + m_halo);
        },
        threads);
    paint(frame, threads);
    next.wait();
    if (m_streamed)
        std::swap(m_gbuffer, m_next);
    else
        // Rows the next strip's passes no longer read give their memory
        // back: a whole frame holds the survey's chunks and the rows in
        // flight, not every row.
        m_gbuffer.release_rows_above(frame.rows_end() - m_halo);
}

void FrameRenderer::paint(Canvas& frame, int threads)
{
    m_passes[0].run_rows(m_gbuffer, frame, threads);
    if (!m_mix.empty())
        mix_looks(frame, threads);
    // Under the mixed frame, so an object look's edge lies on the paper as
    // the run's look does.
    m_paper.apply(frame, m_gbuffer, threads);
}

void FrameRenderer::mix_looks(Canvas& frame, int threads)
{
    const std::vector<Region> boxes = m_mix.coverage(
        frame.rows_begin(), frame.rows_end(), m_weights, &m_gbuffer);
    Region covered;
    for (size_t v = 0; v < m_mix.size(); ++v) {
        Canvas& look = m_look_frames[v];
        // Lines drawn as vectors are drawn from the run's edges: no look
        // paints raster lines under them.
        if (frame.edges() && !look.edges())
            look.collect_edges(frame.edges()->raster_lines);
        look.set_rows(frame.rows_begin(), frame.rows_end());
        // Only the pixels the look's objects cover are mixed in, so only
        // their box needs its passes (none in a strip without them): a
        // look on a small object costs what the object covers.
        if (boxes[v].npixels() > 0)
            m_passes[v + 1].run_rows(m_gbuffer, look, threads, &boxes[v]);
        covered = covered.bounding(boxes[v]);
    }
    mix_object_looks(frame, m_look_frames, m_weights, m_mask_of_look, covered);
}

std::vector<std::pair<std::string, double>> FrameRenderer::timings() const
{
    std::vector<std::pair<std::string, double>> t = m_passes[0].timings();
    if (m_denoise.on())
        t.insert(t.begin() + 1, {"denoise", m_denoise_seconds});
    double looks = 0;
    for (size_t v = 1; v < m_passes.size(); ++v)
        for (const auto& entry : m_passes[v].timings())
            looks += entry.second;
    if (m_passes.size() > 1)
        t.emplace_back("objects", looks);
    return t;
}

void FrameRenderer::prepare(const GBufferSurvey& survey, bool masks,
                            bool output_has_alpha)
{
    const Region dw = survey.header().data_window(),
                 full = survey.header().display_window();
    m_paper = m_settings.plan->paper().prepare(
        m_color, full.xbegin, full.ybegin, survey.header().has(Role::Beauty),
        output_has_alpha, *m_settings.warnings, m_file.name());
    // The light's noise is measured beside the passes' own survey
    // statistics: each reads the survey's rows alone.
    BackgroundTask denoise(
        [&] { m_denoise = LightDenoise(denoise_strength(m_settings), survey); },
        m_settings.threads);
    m_smoothed_end = dw.ybegin;
    const std::vector<std::string>& names = m_settings.plan->pass_names();
    for (const Plan* plan : plans()) {
        m_passes.push_back(
            plan->prepare(survey, m_color, *m_settings.warnings));
        if (plan == m_settings.plan)
            continue;
        m_look_frames.emplace_back(dw, full, plan->pass_names(), masks,
                                   m_strip_rows);
        std::vector<int> mask_of;
        for (const std::string& name : names) {
            auto at = std::find(plan->pass_names().begin(),
                                plan->pass_names().end(), name);
            mask_of.push_back(at == plan->pass_names().end()
                                  ? -1
                                  : int(at - plan->pass_names().begin()));
        }
        m_mask_of_look.push_back(std::move(mask_of));
    }
    denoise.wait();
}

} // namespace comicpass
