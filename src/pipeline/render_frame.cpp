// comicpass: one frame: decode what the plan asks, run the passes strip by
// strip, write the comic frame, whole or streamed.
#include <comicpass/render.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <future>
#include <new>
#include <optional>
#include <unistd.h>

#include <fmt/format.h>

#include <comicpass/error.h>
#include <comicpass/memory.h>
#include <comicpass/plan.h>

#include "gbuffer/survey.h"
#include "output/frame_writer.h"
#include "pipeline/brushed_strokes.h"
#include "pipeline/frame_renderer.h"
#include "pipeline/input_description.h"
#include "pipeline/render_file.h"
#include "pipeline/vector_source.h"
#include "pipeline/views.h"
#include "util/stopwatch.h"
#include "util/text.h"

namespace comicpass {

namespace {

// "a PNG", "an SVG", "an EXR": the format (output_format_for()) as a
// message names it.
std::string format_with_article(const std::string& format)
{
    if (format == "openexr")
        return "an EXR";
    const std::string name = text::upper(format);
    return (name == "SVG" ? "an " : "a ") + name;
}

bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    return std::filesystem::exists(b, ec) &&
           std::filesystem::equivalent(a, b, ec);
}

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

bool use_strips(const RenderSettings& settings, int rows)
{
    switch (settings.strips) {
    case StripMode::Always:
        return true;
    case StripMode::Never:
        return false;
    case StripMode::Auto:
        break;
    }
    return rows > GBufferSurvey::whole_frame_rows;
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

namespace {

FrameReport render_frame_unguarded(const RenderSettings& settings,
                                   const ColorManagement& color,
                                   const FrameJob& job)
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
                    "{} file holds one view: rendering '{}' of {}; name "
                    "the output with %V for a file per view, or choose "
                    "with --views",
                    format_with_article(output_format_for(job.output)),
                    views[0], text::join(views, ", ")));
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

} // namespace

FrameReport render_frame(const RenderSettings& settings,
                         const ColorManagement& color, const FrameJob& job)
{
    try {
        return render_frame_unguarded(settings, color, job);
    } catch (const std::bad_alloc&) {
        fail(ErrorKind::Processing,
             "{}: out of memory rendering it; expected room for the frame: "
             "stream it in strips (--strips always, fewer rows with "
             "--strip-rows) or render fewer frames at once (--jobs)",
             job.input == "-" ? "<stdin>" : job.input);
    }
}

namespace {

// The frame built a strip at a time, in two buffers: the passes fill one
// while the other is taken by `sink`.
void run_strips(FrameRenderer& render, const RenderSettings& settings,
                bool masks, bool vector_lines, StripSink& sink,
                FrameReport& report)
{
    const Plan& plan = *settings.plan;
    const Region dw = render.gbuffer().data_window(),
                 full = render.gbuffer().display_window();
    const int strip = render.strip_rows();
    std::array<Canvas, 2> strips = {
        Canvas(dw, full, plan.pass_names(), masks, strip),
        Canvas(dw, full, plan.pass_names(), masks, strip)};
    // A vector output draws the outline's lines from its edges, not from
    // raster lines in its image.
    if (vector_lines)
        for (Canvas& canvas : strips)
            canvas.collect_edges(false);
    if (settings.params)
        report.drawn_scale =
            settings.params->drawn_scale_text(plan.pass_names());
    std::future<void> writing;
    render.hold_rows(dw.ybegin, std::min(dw.ybegin + strip, dw.yend));
    for (int s0 = dw.ybegin, k = 0; s0 < dw.yend; s0 += strip, ++k) {
        const int s1 = std::min(s0 + strip, dw.yend);
        Canvas& frame = strips[size_t(k % 2)];
        frame.set_rows(s0, s1);
        render.run_rows(frame, settings.threads, std::min(s1 + strip, dw.yend));
        const auto wait_start = Clock::now();
        if (writing.valid())
            writing.get(); // the other buffer, now free again
        writing = std::async(std::launch::async,
                             [&sink, &frame] { sink.write(frame); });
        report.write_wait_seconds += seconds_since(wait_start);
    }
    const auto finish_start = Clock::now();
    if (writing.valid())
        writing.get();
    sink.finish();
    report.write_wait_seconds += seconds_since(finish_start);
    report.decode_seconds = render.decode_seconds();
    report.pass_seconds = render.timings();
    report.strips = render.streamed();
}

} // namespace

namespace {

// Both sinks, the memory's first: it copies the strip, the file's writer
// then consumes it.
class BothSinks final : public StripSink {
public:
    BothSinks(StripSink& memory, StripSink& file)
        : m_memory(memory), m_file(file)
    {
    }
    void write(Canvas& frame) override
    {
        m_memory.write(frame);
        m_file.write(frame);
    }
    void finish() override
    {
        m_memory.finish();
        m_file.finish();
    }

private:
    StripSink &m_memory, &m_file;
};

// The frame kept in memory, in `image`, which is given its windows.
std::unique_ptr<MemoryImage> memory_image(RenderedImage& image,
                                          const Region& dw, const Region& full,
                                          const ColorManagement& color,
                                          int threads)
{
    image.x = dw.xbegin;
    image.y = dw.ybegin;
    image.width = dw.width();
    image.height = dw.height();
    image.display_x = full.xbegin;
    image.display_y = full.ybegin;
    image.display_width = full.width();
    image.display_height = full.height();
    return std::make_unique<MemoryImage>(color, dw, threads, image.rgba);
}

} // namespace

FrameReport render_file(const GBufferFile& file,
                        const RenderSettings& run_settings,
                        const ColorManagement& color, int frame_number,
                        const OutputOptions& out,
                        const std::vector<ExtraPart>& view_parts,
                        RenderedImage* image)
{
    file.check_flat(); // before the roles: a deep file's are all "missing"
    const SizedForFrame sized(run_settings, file);
    const RenderSettings& settings = sized.settings();
    FrameRenderer render(file, settings, color, frame_number);
    const bool to_file = !out.path.empty();
    // JPEG keeps no alpha: it always gets paper.
    render.start(to_file && out.masks,
                 !to_file || output_format_for(out.path) != "jpeg");
    const Region dw = render.gbuffer().data_window(),
                 full = render.gbuffer().display_window();
    std::unique_ptr<MemoryImage> memory =
        image ? memory_image(*image, dw, full, color, settings.threads)
              : nullptr;
    FrameReport report;
    const std::vector<std::string>& passes = settings.plan->pass_names();
    // Brushed strokes are drawn over the whole frame once every strip's
    // edges are in (a vector output draws its own strokes).
    const bool to_vector =
        to_file && is_vector_format(output_format_for(out.path));
    const bool brushed = !to_vector && settings.params &&
                         draws_brushed_strokes(*settings.params, passes);
    if ((to_vector || brushed) && settings.params && settings.warnings)
        warn_of_what_strokes_leave_out(*settings.params, to_vector,
                                       render.plans().size() > 1, file.name(),
                                       *settings.warnings);
    std::optional<BrushedStrokeSink> brush;
    const auto brushed_into = [&](StripSink& sink, bool masks) -> StripSink& {
        if (!brushed)
            return sink;
        brush.emplace(
            dw, full, passes, masks,
            stroke_brush(*settings.params, color, frame_number, passes), sink);
        return *brush;
    };
    if (!to_file) {
        run_strips(render, settings, false, brushed,
                   brushed_into(*memory, false), report);
        return report;
    }
    // The reader's decodes are thread-safe (Core's per chunk, the C++
    // library's under the file's lock), so the writer may read kept layers
    // beside the decoder.
    std::optional<VectorSource> vector;
    if (to_vector)
        vector = vector_source(file, render.mapping(), settings, color,
                               frame_number);
    FrameWriter writer(
        // The header of the part the frame was made from (its view, its
        // name), not necessarily the file's first.
        describe_input(file, render.gbuffer().metadata),
        [&file](int part, int y0, int y1) {
            return file.read_native(part, y0, y1);
        },
        out, color, dw, full, settings.plan->pass_names(), view_parts,
        vector ? &*vector : nullptr);
    writer.set_outside_fill([&render](int y, int x0, int x1, float* rgba) {
        render.paper().fill(y, x0, x1, rgba);
    });
    if (memory) {
        BothSinks both(*memory, writer);
        run_strips(render, settings, out.masks, to_vector || brushed,
                   brushed_into(both, out.masks), report);
    } else {
        run_strips(render, settings, out.masks, to_vector || brushed,
                   brushed_into(writer, out.masks), report);
    }
    if (out.path == "-")
        report.exr_bytes = std::move(writer.bytes());
    return report;
}

RenderedImage render_image(const RenderSettings& settings,
                           const ColorManagement& color, ImageSource source,
                           int frame_number)
{
    const std::string name = !source.name.empty()   ? source.name
                             : source.bytes.empty() ? source.path
                                                    : "<memory>";
    const auto t0 = std::chrono::steady_clock::now();
    try {
        GBufferFile file =
            source.bytes.empty()
                ? GBufferFile::open(source.path, settings.max_pixels)
                : GBufferFile::open_memory(name, std::move(source.bytes),
                                           settings.max_pixels);
        RenderSettings one = settings;
        const std::vector<std::string> views =
            views_to_render(file, settings.views);
        if (!views.empty())
            one.mapping.view = views[0];
        if (views.size() > 1 && settings.warnings)
            settings.warnings->warn(
                file.name(),
                fmt::format("an image in memory holds one view: rendering "
                            "'{}' of {}; choose one with the views setting",
                            views[0], text::join(views, ", ")));
        OutputOptions out = settings.output;
        out.threads = settings.threads;
        if (!out.path.empty())
            check_output_path(out.path, name, out);
        RenderedImage image;
        image.report =
            render_file(file, one, color, frame_number, out, {}, &image);
        image.report.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                .count();
        return image;
    } catch (const std::bad_alloc&) {
        fail(ErrorKind::Processing,
             "{}: out of memory rendering it; expected room for the frame "
             "and its G-buffer (stream it in strips: RenderSettings::strips)",
             name);
    }
}

} // namespace comicpass
