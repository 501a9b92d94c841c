// comicpass: one frame in progress: decoded whole or surveyed and
// streamed, its passes and object looks run strip by strip.
#include "pipeline/frame_renderer.h"

#include <algorithm>
#include <cstdio>
#include <functional>

#include <comicpass/error.h>

#include "passes/common/lighting.h"
#include "pipeline/input_description.h"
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

// The survey of a streamed frame: decodes the sample rows, with a row of
// context either side, once, in bands of adjacent rows.
class StreamSurvey final : public GBufferSurvey {
public:
    StreamSurvey(const GBufferDecoder& decoder, const GBuffer& header)
        : m_decoder(decoder), m_header(header)
    {
    }
    const GBuffer& header() const override { return m_header; }
    void for_each_row(
        const std::function<void(const GBuffer&, int)>& fn) const override
    {
        if (m_bands.empty())
            decode();
        for (const Band& band : m_bands)
            for (int y : band.rows)
                fn(band.gb, y);
    }

private:
    struct Band {
        GBuffer gb;
        std::vector<int> rows;
    };
    void decode() const
    {
        const Region& dw = m_header.data_window();
        std::vector<int> rows = sample_rows(dw);
        // Room for every band first: a GBuffer is copied, planes and all,
        // when the vector grows (its metadata's move may throw).
        m_bands.reserve(rows.size());
        for (size_t i = 0; i < rows.size();) {
            size_t j = i + 1;
            while (j < rows.size() && rows[j] - rows[j - 1] <= 2)
                ++j;
            const int b0 = std::max(dw.ybegin, rows[i] - 1);
            const int b1 = std::min(dw.yend, rows[j - 1] + 2);
            Band band{m_decoder.make_window(b1 - b0),
                      {rows.begin() + long(i), rows.begin() + long(j)}};
            band.gb.slide_rows(b0, b1);
            band.gb.frame_number = m_header.frame_number;
            m_bands.push_back(std::move(band));
            i = j;
        }
        // A band is a chunk or two: side by side, or one thread inflates
        // them all while the others wait.
        parallel_for(0, int64_t(m_bands.size()), [&](int64_t b) {
            GBuffer& gb = m_bands[size_t(b)].gb;
            m_decoder.read_rows(gb, gb.rows_begin(), gb.rows_end());
        });
    }
    const GBufferDecoder& m_decoder;
    const GBuffer& m_header;
    mutable std::vector<Band> m_bands;
};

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
    m_streamed =
        use_strips(settings, uint64_t(file.part(0).data_window.npixels()));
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
    if (!m_streamed) {
        check_memory(m_file, bytes_per_row * uint64_t(m_file.part(0).height()));
        const auto start = Clock::now();
        m_gbuffer = m_decoder.read_all();
        m_decode_seconds += seconds_since(start);
        m_gbuffer.frame_number = m_frame_number;
        prepare(WholeGBufferSurvey(m_gbuffer), masks, output_has_alpha);
        if (m_denoise.on()) {
            m_denoise.attach(m_gbuffer);
            m_denoise.keep_raw(m_gbuffer, m_gbuffer.rows_begin(),
                               m_gbuffer.rows_end());
            smooth_light(m_gbuffer);
        }
        return;
    }
    // Strips of rows, each with the rows the passes read around it: the
    // memory is a window of rows, whatever the frame's size. The
    // window's edges fall on 16-row EXR chunks, so no chunk is decoded
    // twice.
    GBuffer header = m_decoder.make_window(0);
    header.frame_number = m_frame_number;
    prepare(StreamSurvey(m_decoder, header), masks, output_has_alpha);
    int halo = 0;
    for (const Plan* plan : plans())
        halo = std::max(
            halo, plan->halo_rows([&](Role role) { return header.has(role); }));
    // The light's smoothing reads its own reach around every row the
    // passes read.
    if (m_denoise.on())
        halo += LightDenoise::reach;
    m_halo = round_up(halo, 16);
    check_memory(m_file,
                 bytes_per_row * uint64_t(2 * (m_strip_rows + 2 * m_halo)));
    for (GBuffer* window : {&m_gbuffer, &m_next}) {
        *window = m_decoder.make_window(m_strip_rows + 2 * m_halo);
        window->frame_number = m_frame_number;
        if (m_denoise.on())
            m_denoise.attach(*window);
    }
}

void FrameRenderer::hold_rows(int s0, int s1)
{
    if (m_streamed)
        fill_window(m_gbuffer, nullptr, s0, s1);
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
    m_decoder.read_rows(window, first_new, end);
    m_decode_seconds += seconds_since(start);
    if (m_denoise.on()) {
        m_denoise.keep_raw(window, first_new, end);
        smooth_light(window);
    }
}

void FrameRenderer::smooth_light(GBuffer& window)
{
    const Region& dw = window.data_window();
    const int begin = std::max(m_smoothed_end,
                               window.rows_begin() == dw.ybegin
                                   ? dw.ybegin
                                   : window.rows_begin() + LightDenoise::reach);
    const int end = window.rows_end() == dw.yend
                        ? dw.yend
                        : window.rows_end() - LightDenoise::reach;
    if (end <= begin)
        return;
    const auto start = Clock::now();
    m_denoise.smooth(window, begin, end, m_settings.threads);
    m_smoothed_end = end;
    m_denoise_seconds += seconds_since(start);
}

void FrameRenderer::run_rows(Canvas& frame, int threads, int next_end)
{
    if (!m_streamed || next_end <= frame.rows_end()) {
        paint(frame, threads);
        return;
    }
    // The next strip's window is decoded and smoothed beside the passes,
    // which read only this one: the decode's waits on the file and its
    // serial ends fill with painting.
    BackgroundTask next(
        [&] { fill_window(m_next, &m_gbuffer, frame.rows_end(), next_end); },
        threads);
    paint(frame, threads);
    next.wait();
    std::swap(m_gbuffer, m_next);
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
    m_denoise = LightDenoise(denoise_strength(m_settings), survey);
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
}

} // namespace comicpass
