// comicpass: the views of a multi-view frame.
#include "pipeline/views.h"

#include <algorithm>
#include <memory>

#include <comicpass/error.h>

#include "output/frame_writer.h"
#include "pipeline/render_file.h"
#include "util/text.h"

namespace comicpass {

std::string view_output_path(const std::string& pattern,
                             const std::string& view)
{
    std::string path = text::replace(pattern, "%V", view);
    return text::replace(path, "%v", view.substr(0, 1));
}

bool has_view_pattern(const std::string& path)
{
    return path != view_output_path(path, "x");
}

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

} // namespace comicpass
