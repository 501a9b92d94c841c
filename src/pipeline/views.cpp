// comicpass: the views of a multi-view frame.
#include "pipeline/views.h"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <unistd.h>

#include <comicpass/error.h>

#include "output/frame_writer.h"
#include "output/temp_files.h"
#include "pipeline/render_file.h"
#include "util/text.h"

namespace comicpass {

namespace {

// A view's frame on its way to the multi-part output: a hidden temporary
// file, registered so a signal removes it, and removed with this.
class ViewSpool {
public:
    explicit ViewSpool(std::string path)
        : m_path(std::move(path)), m_registration(m_path)
    {
    }
    ~ViewSpool() { ::unlink(m_path.c_str()); }
    ViewSpool(const ViewSpool&) = delete;
    ViewSpool& operator=(const ViewSpool&) = delete;

private:
    std::string m_path;
    TempFileRegistration m_registration;
};

} // namespace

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
    // The other views first, each streamed as the first one is, into a
    // hidden temporary EXR beside the output (its frame, and the layers
    // kept with it), then copied as parts after the first view's, 64 rows
    // at a time: the memory is one view's, whatever the frame's size, for
    // the disk space of the other views' frames. The spools are removed
    // however the frame ends (and by the signal handler).
    const std::string beside =
        job.output == "-"
            ? (std::filesystem::temp_directory_path() / "comicpass").string()
            : job.output;
    std::vector<std::unique_ptr<ViewSpool>> spools;
    std::vector<ExtraPart> view_parts;
    for (size_t v = 1; v < views.size(); ++v) {
        view_settings.mapping.view = views[v];
        OutputOptions other = out;
        other.view = views[v];
        other.path = temp_path_for(beside + "." + views[v]) + ".exr";
        // Lossless and quick: the output's own compression is applied once,
        // when the part is written.
        other.compression = "zip:1";
        // Read back at once and removed: a crash loses nothing of it.
        other.sync = false;
        other.shown_name =
            fmt::format("{} (its view '{}', spooled beside it)",
                        job.output == "-" ? "<stdout>" : job.output, views[v]);
        spools.push_back(std::make_unique<ViewSpool>(other.path));
        render_file(file, view_settings, color, job.frame, other);
        auto frame = std::make_shared<GBufferFile>(
            GBufferFile::open(other.path, settings.max_pixels));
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
