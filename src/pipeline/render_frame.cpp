// comicpass: one frame: decode what the plan asks, run the passes strip by
// strip, write the comic frame, whole or streamed.
#include <comicpass/render.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <future>
#include <optional>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <comicpass/error.h>
#include <comicpass/object_looks.h>
#include <comicpass/plan.h>

#include "output/frame_writer.h"
#include "pipeline/object_look_mix.h"
#include "pipeline/prepared_frame.h"
#include "pipeline/render_file.h"

#include "util/text.h"

namespace comicpass {

namespace {

bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    return std::filesystem::exists(b, ec) &&
           std::filesystem::equivalent(a, b, ec);
}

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

// Bytes per pixel row of G-buffer, frame and masks (at most: floats).
uint64_t row_bytes(const GBufferFile& file,
                   const std::vector<RoleRequest>& roles, size_t passes)
{
    uint64_t floats = 4 + passes; // the frame and its masks
    for (const RoleRequest& r : roles)
        floats += uint64_t(role_channel_count(r.role));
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

// A file's modification time; 0 when it cannot be read.
std::time_t file_time(const std::string& path)
{
    struct stat st;
    return ::stat(path.c_str(), &st) == 0 ? st.st_mtime : 0;
}

// The output's date (capDate) is the input's own, so two runs give the
// same file: its capDate, or Blender's "Date", else the input file's
// modification time.
std::string reproducible_datetime(const GBufferFile& input)
{
    const Metadata& in = input.part(0).metadata;
    std::string dt = in.string("capDate");
    if (dt.empty())
        dt = text::replace(in.string("Date"), "/", ":");
    if (dt.empty() && input.name() != "<stdin>") {
        std::time_t t = file_time(input.name());
        char buf[32];
        std::tm tm{};
        gmtime_r(&t, &tm);
        std::strftime(buf, sizeof(buf), "%Y:%m:%d %H:%M:%S", &tm);
        dt = buf;
    }
    return dt.empty() ? "1970:01:01 00:00:00" : dt;
}

// The colour space the file's header declares (oiio:ColorSpace or
// chromaticities), with a warning when it declares one that cannot be
// honoured.
std::string declared_colorspace(const GBufferFile& file,
                                const ColorManagement& color,
                                const WarningSink& warnings)
{
    const Metadata& header = file.part(0).metadata;
    std::optional<Chromaticities> xy;
    if (const std::optional<std::array<float, 8>> c = header.chromaticities()) {
        xy.emplace();
        std::copy(c->begin(), c->end(), xy->begin());
    }
    const FileColorSpace space =
        color.file_space(header.string("oiio:ColorSpace"), xy);
    if (!space.note.empty())
        warnings.warn(file.name(), space.note);
    return space.name;
}

// What the writer takes from the input's headers.
InputHeader describe_input(const GBufferFile& file,
                           const Metadata& frame_metadata)
{
    InputHeader header;
    header.metadata = frame_metadata;
    header.datetime = reproducible_datetime(file);
    header.parts.resize(size_t(file.part_count()));
    for (int s = 0; s < file.part_count(); ++s) {
        header.parts[size_t(s)].header = file.part(s);
        header.parts[size_t(s)].channel_names.resize(
            size_t(file.part(s).channel_count()));
    }
    for (const ChannelInfo& c : file.channels())
        header.parts[size_t(c.subimage)].channel_names[size_t(c.channel)] =
            c.name;
    return header;
}

int round_up(int n, int multiple)
{
    return (n + multiple - 1) / multiple * multiple;
}

// The survey of a streamed frame: decodes the sample rows, with a row of
// context either side, once, in bands of adjacent rows.
class StreamSurvey final : public FrameSurvey {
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
            m_decoder.read_rows(band.gb, b0, b1);
            band.gb.frame_number = m_header.frame_number;
            m_bands.push_back(std::move(band));
            i = j;
        }
    }
    const GBufferDecoder& m_decoder;
    const GBuffer& m_header;
    mutable std::vector<Band> m_bands;
};

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t)
{
    return std::chrono::duration<double>(Clock::now() - t).count();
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

// Lay each object look's frame over the run's look by its coverage:
// F = F (1 - sum w) + sum w_v F_v, for the colour and each mask the run's
// look has (a pass an object look lacks has mask 0 there). Pixels no object
// look covers keep their bits.
void mix_object_looks(Frame& frame, const std::vector<Frame>& variants,
                      const std::vector<PixelVector>& weights,
                      const std::vector<std::vector<int>>& mask_of_variant)
{
    const int x0 = frame.data_window().xbegin, y0 = frame.rows_begin();
    const size_t pixels = size_t(frame.width()) * size_t(frame.rows_end() - y0);
    float* rgba = frame.rgba(x0, y0);
    const size_t masks = frame.has_masks() ? frame.mask_names().size() : 0;
    for (size_t i = 0; i < pixels; ++i) {
        float total = 0.0f;
        for (const PixelVector& w : weights)
            total += w[i];
        if (total <= 0.0f)
            continue;
        const float keep = std::max(0.0f, 1.0f - total);
        for (int c = 0; c < 4; ++c)
            rgba[4 * i + size_t(c)] *= keep;
        for (size_t k = 0; k < masks; ++k)
            frame.mask(int(k), x0, y0)[i] *= keep;
        for (size_t v = 0; v < variants.size(); ++v) {
            const float w = weights[v][i];
            if (w <= 0.0f)
                continue;
            const float* src = variants[v].rgba(x0, y0) + 4 * i;
            for (int c = 0; c < 4; ++c)
                rgba[4 * i + size_t(c)] += w * src[c];
            for (size_t k = 0; k < masks; ++k)
                if (const int vk = mask_of_variant[v][k]; vk >= 0)
                    frame.mask(int(k), x0, y0)[i] +=
                        w * variants[v].mask_pixels(vk)[i];
        }
    }
}

// The run's settings with the passes built for one file's frame height:
// pixel sizes are given for size.reference_height lines, so a frame of
// another height gets its own plan. The run's plan when the scale is 1.
class SizedForFrame {
public:
    SizedForFrame(const RenderSettings& run, const GBufferFile& file)
        : m_settings(run)
    {
        if (!run.params)
            return; // a plan built without a ParamSet: as given
        m_params.emplace(*run.params);
        m_params->set_frame_height(file.part(0).display_window.height());
        // Object looks resolve their parameters on these, so they scale
        // too, whatever the run's plan needs.
        m_settings.params = &*m_params;
        if (m_params->pixel_scale() != 1.0f) {
            m_plan = std::make_unique<Plan>(run.plan->pass_names(), *m_params);
            m_settings.plan = m_plan.get();
        }
    }
    SizedForFrame(const SizedForFrame&) = delete;
    SizedForFrame& operator=(const SizedForFrame&) = delete;

    const RenderSettings& settings() const { return m_settings; }

private:
    std::optional<ParamSet> m_params;
    std::unique_ptr<Plan> m_plan;
    RenderSettings m_settings;
};

// One frame in progress: its decoder, the G-buffer (every row, or a window
// sliding down the frame) and the passes prepared for it: the run's plan,
// and one per combination of object looks the frame has.
class FrameRender {
public:
    FrameRender(const GBufferFile& file, const RenderSettings& settings,
                const ColorManagement& color, int frame_number)
        : m_file(file), m_settings(settings), m_color(color),
          m_mapping(file.map_aovs(settings.mapping)),
          m_mix(settings.object_looks.empty()
                    ? ObjectLookMix()
                    : ObjectLookMix(file, m_mapping, settings.object_looks,
                                    *settings.params,
                                    settings.plan->pass_names(),
                                    *settings.warnings)),
          m_roles(roles_of_plans(plans(), file, m_mapping)),
          m_decoder(file.decoder(
              m_mapping, m_roles,
              color.input_converter(
                  declared_colorspace(file, color, *settings.warnings),
                  settings.threads))),
          m_frame_number(frame_number),
          m_strip_rows(round_up(std::max(16, settings.strip_rows), 16))
    {
        for (const std::string& warning : m_mapping.warnings)
            settings.warnings->warn(file.name(), warning);
        m_streamed =
            use_strips(settings, uint64_t(file.part(0).data_window.npixels()));
    }

    bool streamed() const { return m_streamed; }
    int strip_rows() const { return m_strip_rows; }
    const GBuffer& gbuffer() const { return m_gbuffer; }
    double decode_seconds() const { return m_decode_seconds; }

    // The run's plan, then the object looks'.
    std::vector<const Plan*> plans() const
    {
        std::vector<const Plan*> all = {m_settings.plan};
        for (size_t v = 0; v < m_mix.size(); ++v)
            all.push_back(&m_mix.plan(v));
        return all;
    }

    // Decode (whole) or survey (streamed) the frame and prepare the passes.
    void start(bool masks)
    {
        size_t passes = 0;
        for (const Plan* plan : plans())
            passes += plan->size();
        const uint64_t bytes_per_row = row_bytes(m_file, m_roles, passes);
        if (!m_streamed) {
            check_memory(m_file,
                         bytes_per_row * uint64_t(m_file.part(0).height()));
            const auto start = Clock::now();
            m_gbuffer = m_decoder.read_all();
            m_decode_seconds += seconds_since(start);
            m_gbuffer.frame_number = m_frame_number;
            prepare(WholeFrameSurvey(m_gbuffer), masks);
            return;
        }
        // Strips of rows, each with the rows the passes read around it: the
        // memory is a window of rows, whatever the frame's size. The
        // window's edges fall on 16-row EXR chunks, so no chunk is decoded
        // twice.
        GBuffer header = m_decoder.make_window(0);
        header.frame_number = m_frame_number;
        prepare(StreamSurvey(m_decoder, header), masks);
        int halo = 0;
        for (const Plan* plan : plans())
            halo = std::max(halo, plan->halo_rows([&](Role role) {
                return header.has(role);
            }));
        m_halo = round_up(halo, 16);
        check_memory(m_file,
                     bytes_per_row * uint64_t(m_strip_rows + 2 * m_halo));
        m_gbuffer = m_decoder.make_window(m_strip_rows + 2 * m_halo);
        m_gbuffer.frame_number = m_frame_number;
    }

    // Make the G-buffer hold rows [s0, s1) and the halo around them.
    void hold_rows(int s0, int s1)
    {
        if (!m_streamed)
            return;
        const Region& dw = m_gbuffer.data_window();
        const auto start = Clock::now();
        const int end = std::min(dw.yend, s1 + m_halo);
        const int first_new =
            m_gbuffer.slide_rows(std::max(dw.ybegin, s0 - m_halo), end);
        m_decoder.read_rows(m_gbuffer, first_new, end);
        m_decode_seconds += seconds_since(start);
    }

    // Paint the rows `frame` holds: the run's look, then each object look
    // where its objects are, mixed in by their coverage.
    void run_rows(Frame& frame, int threads)
    {
        m_passes[0].run_rows(m_gbuffer, frame, threads);
        if (m_mix.empty())
            return;
        m_mix.coverage(frame.rows_begin(), frame.rows_end(), m_weights);
        for (size_t v = 0; v < m_mix.size(); ++v) {
            Frame& look = m_look_frames[v];
            look.set_rows(frame.rows_begin(), frame.rows_end());
            // A strip without the look's objects needs none of its passes.
            if (std::any_of(m_weights[v].begin(), m_weights[v].end(),
                            [](float w) { return w > 0.0f; }))
                m_passes[v + 1].run_rows(m_gbuffer, look, threads);
            else
                m_weights[v].assign(m_weights[v].size(), 0.0f);
        }
        mix_object_looks(frame, m_look_frames, m_weights, m_mask_of_look);
    }

    // Seconds per pass of the run's look, and of the object looks in all.
    std::vector<std::pair<std::string, double>> timings() const
    {
        std::vector<std::pair<std::string, double>> t = m_passes[0].timings();
        double looks = 0;
        for (size_t v = 1; v < m_passes.size(); ++v)
            for (const auto& entry : m_passes[v].timings())
                looks += entry.second;
        if (m_passes.size() > 1)
            t.emplace_back("objects", looks);
        return t;
    }

private:
    void prepare(const FrameSurvey& survey, bool masks)
    {
        const Region dw = survey.header().data_window(),
                     full = survey.header().display_window();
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
    GBuffer m_gbuffer;
    std::vector<PreparedFrame> m_passes; // the run's plan first
    std::vector<Frame> m_look_frames;    // one per object look combination
    std::vector<std::vector<int>> m_mask_of_look; // run's mask -> look's
    std::vector<PixelVector> m_weights;
    double m_decode_seconds = 0;
};

} // namespace

std::string strip_mode_name(StripMode mode)
{
    switch (mode) {
    case StripMode::Always:
        return "always";
    case StripMode::Never:
        return "never";
    case StripMode::Auto:
        break;
    }
    return "auto";
}

StripMode strip_mode_from_name(const std::string& name)
{
    return name == "always"  ? StripMode::Always
           : name == "never" ? StripMode::Never
                             : StripMode::Auto;
}

bool use_strips(const RenderSettings& settings, uint64_t pixels)
{
    switch (settings.strips) {
    case StripMode::Always:
        return true;
    case StripMode::Never:
        return false;
    case StripMode::Auto:
        break;
    }
    return pixels >= strip_threshold_pixels;
}

void check_output_path(const std::string& output, const std::string& input,
                       const OutputOptions& options)
{
    check_output_options(output, options);
    if (output == "-") {
        if (::isatty(STDOUT_FILENO))
            fail_setting(ErrorKind::Usage, {"output", "-"},
                         "standard output is a terminal; refusing to write "
                         "binary EXR data "
                         "to it (redirect it to a file or a pipe)");
        return;
    }
    if (input != "-" && same_file(input, output))
        fail_setting(
            ErrorKind::Usage, {"output", output},
            "is the input file; comicpass never writes over its input");
    std::string dir = std::filesystem::path(output).parent_path().string();
    if (dir.empty())
        dir = ".";
    if (std::error_code ec; !std::filesystem::is_directory(dir, ec))
        fail(ErrorKind::Output, "{}: the output folder '{}' does not exist",
             output, dir);
    if (::access(dir.c_str(), W_OK) != 0)
        fail(ErrorKind::Output,
             "{}: the output folder '{}' is not writable: {}", output, dir,
             std::strerror(errno));
}

std::string view_output_path(const std::string& pattern,
                             const std::string& view)
{
    std::string path = text::replace(pattern, "%V", view);
    return text::replace(path, "%v", view.substr(0, 1));
}

namespace {

// Whether an output name makes a file per view (has %V or %v).
bool has_view_pattern(const std::string& path)
{
    return path != view_output_path(path, "x");
}

// The views of `file` to render: those asked for (each checked), else all.
std::vector<std::string> views_to_render(const GBufferFile& file,
                                         const std::vector<std::string>& asked)
{
    if (asked.empty())
        return file.views();
    for (const std::string& view : asked)
        if (std::find(file.views().begin(), file.views().end(), view) ==
            file.views().end())
            fail_setting(ErrorKind::Usage, {"views", text::join(asked, ",")},
                         "{}: has no view '{}'; expected {}", file.name(), view,
                         file.views().empty()
                             ? std::string("a multi-view file")
                             : "one of: " + text::join(file.views(), ", "));
    return asked;
}

// Every view of a multi-view frame: one file each for a %V output, else
// the first view's frame with the others' as parts after it.
FrameReport render_views(const GBufferFile& file,
                         const RenderSettings& settings,
                         const ColorManagement& color, const FrameJob& job,
                         const std::vector<std::string>& views)
{
    RenderSettings view_settings = settings;
    OutputOptions out = settings.output;
    out.threads = settings.threads;
    if (has_view_pattern(job.output)) {
        FrameReport report;
        std::vector<std::string> outputs;
        for (const std::string& view : views) {
            view_settings.mapping.view = view;
            out.path = view_output_path(job.output, view);
            out.view = view;
            report = render_file(file, view_settings, color, job.frame, out);
            outputs.push_back(out.path);
        }
        report.outputs = outputs;
        return report;
    }
    // The other views first, each an EXR in memory (its frame, and the
    // layers kept with it), written as parts after the first view's.
    OutputOptions other = out;
    other.path = "-";
    std::vector<ExtraPart> view_parts;
    for (size_t v = 1; v < views.size(); ++v) {
        view_settings.mapping.view = views[v];
        other.view = views[v];
        auto frame = std::make_shared<GBufferFile>(GBufferFile::open_memory(
            views[v], render_file(file, view_settings, color, job.frame, other)
                          .exr_bytes));
        PartHeader part = frame->part(0);
        part.name = views[v];
        part.view = views[v];
        view_parts.push_back({part, [frame](int y0, int y1) {
                                  return frame->read_native(0, y0, y1);
                              }});
    }
    view_settings.mapping.view = views[0];
    out.view = views[0];
    out.path = job.output;
    return render_file(file, view_settings, color, job.frame, out, view_parts);
}

} // namespace

std::vector<std::string> frame_outputs(const RenderSettings& settings,
                                       const FrameJob& job)
{
    if (job.output == "-" || !has_view_pattern(job.output))
        return {job.output};
    std::vector<std::string> paths;
    try {
        const GBufferFile file =
            GBufferFile::open(job.input, settings.max_pixels);
        const std::vector<std::string> views =
            views_to_render(file, settings.views);
        if (views.empty()) // no views: the name is taken as it is
            return {job.output};
        for (const std::string& view : views)
            paths.push_back(view_output_path(job.output, view));
    } catch (const Error&) {
        return {}; // rendering will say what is wrong with the input
    }
    return paths;
}

FrameReport render_frame(const RenderSettings& settings,
                         const ColorManagement& color, const FrameJob& job)
{
    const auto t0 = std::chrono::steady_clock::now();
    GBufferFile file = GBufferFile::open(job.input, settings.max_pixels);
    OutputOptions out = settings.output;
    out.path = job.output;
    out.threads = settings.threads;
    const std::vector<std::string> views =
        views_to_render(file, settings.views);
    const bool per_view_names = has_view_pattern(job.output);
    FrameReport report;
    if (!views.empty() &&
        (per_view_names ||
         (views.size() > 1 && output_format_for(job.output) == "openexr")))
        report = render_views(file, settings, color, job, views);
    else {
        RenderSettings one = settings;
        if (!views.empty()) {
            one.mapping.view = views[0];
            out.view = views[0];
        }
        if (views.size() > 1)
            settings.warnings->warn(
                file.name(),
                fmt::format(
                    "a {} file holds one view: rendering '{}' of {}; name "
                    "the output with %V for a file per view, or choose "
                    "with --views",
                    output_format_for(job.output), views[0],
                    text::join(views, ", ")));
        report = render_file(file, one, color, job.frame, out);
    }
    if (job.output == "-") {
        const std::vector<unsigned char>& bytes = report.exr_bytes;
        if (std::fwrite(bytes.data(), 1, bytes.size(), stdout) !=
                bytes.size() ||
            std::fflush(stdout) != 0)
            fail(ErrorKind::Output, "<stdout>: write failed: {}",
                 std::strerror(errno));
    }
    report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    return report;
}

FrameReport render_file(const GBufferFile& file,
                        const RenderSettings& run_settings,
                        const ColorManagement& color, int frame_number,
                        const OutputOptions& out,
                        const std::vector<ExtraPart>& view_parts)
{
    file.check_flat(); // before the roles: a deep file's are all "missing"
    const SizedForFrame sized(run_settings, file);
    const RenderSettings& settings = sized.settings();
    FrameRender render(file, settings, color, frame_number);
    render.start(out.masks);
    // The comic frame is built a strip at a time, in two buffers: the
    // passes fill one while the other is written.
    const Plan& plan = *settings.plan;
    const Region dw = render.gbuffer().data_window(),
                 full = render.gbuffer().display_window();
    const int strip = render.strip_rows();
    std::array<Frame, 2> strips = {
        Frame(dw, full, plan.pass_names(), out.masks, strip),
        Frame(dw, full, plan.pass_names(), out.masks, strip)};
    // The reader's decodes are thread-safe (Core's per chunk, the C++
    // library's under the file's lock), so the writer may read kept layers
    // beside the decoder.
    FrameWriter writer(
        // The header of the part the frame was made from (its view, its
        // name), not necessarily the file's first.
        describe_input(file, render.gbuffer().metadata),
        [&file](int part, int y0, int y1) {
            return file.read_native(part, y0, y1);
        },
        out, color, dw, full, plan.pass_names(), view_parts);
    FrameReport report;
    std::future<void> writing;
    for (int s0 = dw.ybegin, k = 0; s0 < dw.yend; s0 += strip, ++k) {
        const int s1 = std::min(s0 + strip, dw.yend);
        render.hold_rows(s0, s1);
        Frame& frame = strips[size_t(k % 2)];
        frame.set_rows(s0, s1);
        render.run_rows(frame, settings.threads);
        const auto wait_start = Clock::now();
        if (writing.valid())
            writing.get(); // the other buffer, now free again
        writing = std::async(std::launch::async,
                             [&writer, &frame] { writer.write(frame); });
        report.write_wait_seconds += seconds_since(wait_start);
    }
    const auto finish_start = Clock::now();
    if (writing.valid())
        writing.get();
    writer.finish();
    report.write_wait_seconds += seconds_since(finish_start);
    report.decode_seconds = render.decode_seconds();
    report.pass_seconds = render.timings();
    report.strips = render.streamed();
    if (out.path == "-")
        report.exr_bytes = std::move(writer.bytes());
    return report;
}

} // namespace comicpass
