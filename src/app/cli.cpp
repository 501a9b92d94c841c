// comicpass: the command line. It parses the options the option table
// declares, turns them into the library's settings and dispatches; errors
// from anywhere below arrive here as comicpass::Error, and only here are
// they printed, given the flag that carried their setting and an exit code.
#include "app/cli.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstring>
#include <iostream>
#include <optional>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/plan.h>
#include <comicpass/render.h>

#include "gbuffer/gbuffer_file.h"
#include "output/temp_files.h"

#include "app/cli_args.h"
#include "app/cli_completion.h"
#include "app/cli_options.h"
#include "app/cli_progress.h"
#include "app/cli_text.h"
#include "exr/zip.h"
#include "util/parallel.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;

namespace {

// A sequence's frames, for the summary a signal prints: lock-free, read
// by the handler.
std::atomic<int> g_frames_total{0}, g_frames_finished{0};

// `n` in decimal into `out` (at least 12 bytes), without allocating.
const char* decimal(int n, char* out)
{
    char digits[12];
    int len = 0;
    unsigned v = n < 0 ? 0u : unsigned(n);
    do
        digits[len++] = char('0' + v % 10);
    while ((v /= 10) && len < 11);
    for (int i = 0; i < len; ++i)
        out[i] = digits[len - 1 - i];
    out[len] = 0;
    return out;
}

void on_signal(int sig)
{
    // Only async-signal-safe calls: unlink, write and _exit.
    remove_temp_files();
    const char* name = sig == SIGINT    ? "SIGINT"
                       : sig == SIGTERM ? "SIGTERM"
                       : sig == SIGHUP  ? "SIGHUP"
                                        : "SIGQUIT";
    char finished[12], total[12], left[12];
    const int all = g_frames_total.load(), done = g_frames_finished.load();
    const char* parts[] = {
        "comicpass: stopped by ",
        name,
        "; the outputs being written were removed",
        all > 0 ? "; " : "",
        all > 0 ? decimal(done, finished) : "",
        all > 0 ? " of " : "",
        all > 0 ? decimal(all, total) : "",
        all > 0 ? " frames finished (kept), " : "",
        all > 0 ? decimal(all - done, left) : "",
        all > 0 ? " not (rerun with --skip-existing to finish them)" : "",
        "\n"};
    for (const char* part : parts)
        if (::write(STDERR_FILENO, part, std::strlen(part)) < 0)
            break;
    ::_exit(128 + sig);
}

// A closed terminal or session (HUP) and SIGQUIT end a run as TERM does.
// Past `ulimit -f` (SIGXFSZ) and on a closed pipe (SIGPIPE), the write
// fails instead, and is reported and cleaned up as any failed write.
void handle_signals()
{
    struct sigaction stop {};
    stop.sa_handler = on_signal;
    sigemptyset(&stop.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT})
        sigaction(sig, &stop, nullptr);
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    for (int sig : {SIGXFSZ, SIGPIPE})
        sigaction(sig, &ignore, nullptr);
}

std::pair<std::string, std::string> split_assignment(const std::string& text,
                                                     const char* flag)
{
    size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0)
        fail(ErrorKind::Usage, "{} {}: expected KEY=VALUE", flag, text);
    return {text::strip(text.substr(0, eq)), text.substr(eq + 1)};
}

// The flag that carries a library setting, as the start of a message:
// "--passes: ", "--aov albedo=X: ".
std::string flag_prefix(const Setting& setting)
{
    if (setting.empty())
        return "";
    const std::string flag = flag_for_setting(setting.key);
    return setting.value.empty() ? flag + ": "
                                 : flag + " " + setting.value + ": ";
}

// The texts that need no input file; nullopt when none was asked for.
std::optional<std::string> reference_text(const Options& opt)
{
    if (opt.version)
        return version_text();
    if (opt.list_params && opt.looks.empty() && opt.sets.empty())
        return opt.json ? params_json() : params_text();
    if (opt.print_man)
        return man_text();
    if (!opt.print_completion.empty())
        return completion_script(opt.print_completion);
    if (opt.print_params_markdown)
        return params_markdown();
    if (opt.list_renderers)
        return opt.json ? renderers_json() : renderers_text();
    if (opt.print_ocio_config)
        return std::string(embedded_ocio_config());
    return std::nullopt;
}

// The colour options, with the --colorspace pairs each checked.
ColorOptions color_options(const Options& opt)
{
    ColorOptions c = opt.color;
    for (const std::string& a : opt.colorspaces) {
        auto [role, space] = split_assignment(a, "--colorspace");
        c.input_spaces.emplace_back(role_named(role, "--colorspace " + a, true),
                                    space);
    }
    return c;
}

// The run's look: the look options, --set, --passes and --set-for, as the
// library resolves them.
RunLook run_look(const Options& opt)
{
    std::vector<LookSetting> sets;
    for (const std::string& s : opt.sets) {
        auto [key, value] = split_assignment(s, "--set");
        sets.push_back({key, value, "--set " + s});
    }
    std::vector<ObjectSetting> object_sets;
    for (size_t i = 0; i + 1 < opt.set_for.size(); i += 2)
        object_sets.push_back(
            {opt.set_for[i], opt.set_for[i + 1],
             format("--set-for {} {}", opt.set_for[i], opt.set_for[i + 1])});
    RunLook look =
        resolve_look(opt.looks, sets,
                     opt.passes.empty() ? std::vector<std::string>()
                                        : text::splits(opt.passes, ","),
                     object_sets);
    if (!opt.quiet)
        for (const std::string& renamed : look.params.renamed_keys_used())
            StderrLines::print("comicpass: warning: " + renamed);
    return look;
}

std::vector<std::string> view_list(const Options& opt)
{
    std::vector<std::string> views;
    for (const std::string& v : text::splits(opt.views, ",")) {
        const std::string view(text::strip(v));
        if (view.empty())
            continue;
        // A view twice would be rendered twice: two parts of one view in a
        // multi-part output, or one file written over by the other.
        if (std::find(views.begin(), views.end(), view) != views.end())
            fail_setting(ErrorKind::Usage, {"views", opt.views},
                         "view '{}' is named twice; expected each view once",
                         view);
        views.push_back(view);
    }
    return views;
}

MappingOptions mapping_options(const Options& opt)
{
    MappingOptions m = opt.render.mapping;
    // --list-aovs maps the first view asked for.
    if (const std::vector<std::string> views = view_list(opt); !views.empty())
        m.view = views.front();
    for (const std::string& a : opt.aovs) {
        auto [role, layer] = split_assignment(a, "--aov");
        m.overrides.emplace_back(role_named(role, "--aov " + a), layer);
    }
    return m;
}

// The options' render settings, with what the run resolved.
RenderSettings render_settings(const Options& opt, const Plan& plan,
                               const ParamSet& params,
                               std::vector<ObjectLook> object_looks,
                               const WarningSink& warnings)
{
    RenderSettings settings = opt.render;
    settings.plan = &plan;
    settings.params = &params;
    settings.object_looks = std::move(object_looks);
    settings.warnings = &warnings;
    settings.mapping = mapping_options(opt);
    settings.mapping.view.clear(); // render_frame() goes through the views
    settings.views = view_list(opt);
    return settings;
}

// The frames to render, every output checked before any pixel is decoded.
std::vector<FrameJob> frame_jobs(const Options& opt, bool sequence,
                                 const OutputOptions& output)
{
    std::vector<FrameJob> jobs;
    if (sequence) {
        jobs = expand_sequence(opt.input, opt.output, opt.frames,
                               opt.frames_clamp, opt.batch.keep_going);
    } else {
        const int frame = opt.frame >= 0 ? opt.frame
                          : opt.input == "-"
                              ? 1
                              : frame_number_from_name(opt.input);
        jobs.push_back({frame, opt.input, opt.output});
    }
    for (const FrameJob& job : jobs)
        check_output_path(job.output, job.input, output);
    return jobs;
}

int render_single(const Options& opt, const RenderSettings& settings,
                  const ColorManagement& color, const FrameJob& job)
{
    const FrameReport report = render_frame(settings, color, job);
    if (opt.quiet || job.output == "-")
        return 0;
    std::cerr << "comicpass: wrote "
              << (report.outputs.empty() ? job.output
                                         : text::join(report.outputs, ", "));
    if (!opt.verbose) {
        std::cerr << "\n";
        return 0;
    }
    std::cerr << format(" in {:.3f} s ({})\n", report.seconds,
                        report.strips ? "streamed in strips" : "whole frame")
              << format("comicpass:   scale    {}\n", report.drawn_scale)
              << format(
                     "comicpass:   decode   {:.3f} s (wall; beside the passes "
                     "once the survey is read)\n"
                     "comicpass:   write    {:.3f} s (wall, waiting for the "
                     "writer)\n",
                     report.decode_seconds, report.write_wait_seconds);
    for (const auto& [pass, secs] : report.pass_seconds)
        std::cerr << format("comicpass:   {:<8} {:.3f} s ({})\n", pass, secs,
                            pass == "prepare"   ? "serial"
                            : pass == "denoise" ? "wall, the light passes"
                                                : "thread time");
    return 0;
}

int render_sequence(const Options& opt, const RenderSettings& settings,
                    const ColorManagement& color,
                    const std::vector<FrameJob>& jobs, int parallel)
{
    const int nframes = int(jobs.size());
    Progress progress(nframes, opt.quiet, opt.verbose);
    g_frames_total = nframes;
    BatchObserver observer;
    observer.frame_done = [&](const FrameJob& job, const FrameReport& r, int n,
                              int) {
        ++g_frames_finished;
        progress.done(job, r, n);
    };
    observer.frame_skipped = [&](const FrameJob& job, int n, int) {
        ++g_frames_finished;
        progress.skipped(job, n);
    };
    observer.frame_failed = [&](const FrameJob& job, const Error& error, int n,
                                int) {
        ++g_frames_finished;
        progress.failed(job, flag_prefix(error.setting()) + error.what(), n);
    };
    BatchOptions batch = opt.batch;
    batch.jobs = parallel;
    const BatchResult result =
        run_batch(settings, color, jobs, batch, observer);
    progress.finish();
    std::string summary = format(
        "comicpass: {} frame{}: {} done, {} skipped, {} failed", nframes,
        nframes == 1 ? "" : "s", result.done, result.skipped, result.failed);
    if (result.failed) {
        std::vector<int> failed = result.failed_frames;
        std::sort(failed.begin(), failed.end());
        summary += " (frames " + frame_ranges(failed) + ")";
    }
    const int not_started =
        nframes - result.done - result.skipped - result.failed;
    if (not_started > 0)
        summary +=
            format(", {} not started after the first failure", not_started);
    if (!opt.quiet || result.failed)
        std::cerr << summary << "\n";
    return result.failed ? 1 : 0;
}

int run(const Options& opt)
{
    if (std::optional<std::string> text = reference_text(opt)) {
        std::cout << *text;
        return 0;
    }
    // A render's thread pools start while the config is read and the file
    // opened.
    std::optional<ThreadPoolStart> pool_start;
    if (!opt.input.empty() && !opt.output.empty() && !opt.list_colorspaces &&
        !opt.list_params && !opt.list_aovs)
        pool_start.emplace();
    // Colour management first: a bad colour-space name is a usage error
    // before any file is opened.
    const ColorManagement color(color_options(opt));
    if (opt.list_colorspaces) {
        std::cout << (opt.json ? color.describe_json() : color.describe());
        return 0;
    }
    RunLook look = run_look(opt);
    const ParamSet& params = look.params;
    const Plan plan(look.passes, params);
    if (opt.list_params) { // what a look and --set make of the defaults
        std::cout << (opt.json ? params_json(&params) : params_text(&params));
        return 0;
    }
    if (opt.input.empty())
        fail(ErrorKind::Usage,
             "no INPUT given; expected an EXR file or - for stdin (see "
             "--help)");
    if (opt.list_aovs) {
        GBufferFile file = GBufferFile::open(opt.input, opt.render.max_pixels);
        const AovMapping mapping = file.map_aovs(mapping_options(opt));
        std::cout << (opt.json ? aovs_json(file, mapping, params, plan)
                               : aovs_text(file, mapping, params, plan));
        return 0;
    }
    if (opt.output.empty())
        fail(ErrorKind::Usage,
             "no output given; expected -o FILE (.exr, .png, .jpg, .tif) "
             "or -o - for stdout");
    // Each distinct fallback once, however many frames report it.
    const WarningList warnings([quiet = opt.quiet](const std::string& line) {
        if (!quiet)
            StderrLines::print("comicpass: warning: " + line);
    });
    RenderSettings settings = render_settings(
        opt, plan, params, std::move(look.object_looks), warnings);
    const bool sequence = opt.input != "-" && (is_sequence_pattern(opt.input) ||
                                               !opt.frames.empty());
    if (sequence && opt.frame >= 0)
        fail_setting(ErrorKind::Usage, {"frame", std::to_string(opt.frame)},
                     "sets the frame number of a single input; with the "
                     "sequence {}, choose frames with --frames {}",
                     opt.input, opt.frame);
    const std::vector<FrameJob> jobs =
        frame_jobs(opt, sequence, settings.output);
    if (jobs.empty()) {
        if (!opt.quiet)
            std::cerr << format("comicpass: {}: frames {} are all past the "
                                "ends of the sequence (--frames-clamp): "
                                "nothing to do\n",
                                opt.input, opt.frames);
        return 0;
    }
    const ThreadShare share =
        share_threads(opt.threads, opt.jobs, int(jobs.size()));
    settings.threads = share.threads_per_frame;
    if (!sequence)
        return render_single(opt, settings, color, jobs[0]);
    const int status = render_sequence(opt, settings, color, jobs, share.jobs);
    // Each warning was printed once, with its first frame.
    if (!opt.quiet)
        for (const WarningList::Repeated& r : warnings.repeated())
            std::cerr << format("comicpass: the warning \"{}\" applies to {} "
                                "of the {} frames\n",
                                text::ellipsis(r.message, 60), r.sources,
                                jobs.size());
    return status;
}

} // namespace

int run_cli(int argc, char** argv)
{
    give_libdeflate_pooled_memory();
    handle_signals();

    Options opt;
    CLI::App app{"comicpass: comic-book frames from multi-layer EXR G-buffers",
                 "comicpass"};
    add_options(app, opt);
    // Built only if CLI11 prints its help: the parameter table's text costs
    // every run a millisecond otherwise.
    app.footer([] {
        return "Passes:\n" + passes_text() + "\nParameters:\n" + params_text() +
               "\nExit codes: 0 success, 1 input/processing/output error, 2 "
               "usage error.";
    });
    for (int i = 1; i < argc; ++i)
        if (std::strcmp(argv[i], "-h") == 0 ||
            std::strcmp(argv[i], "--help") == 0) {
            std::cout << help_text(passes_text());
            return 0;
        }
    try {
        check_arguments(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const Error& e) {
        std::cerr << "comicpass: " << e.what() << "\n";
        return e.exit_code();
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "comicpass: " << e.what() << " (see comicpass --help)\n";
        return 2;
    }

    try {
        // Decoding threads inside OpenEXR follow --threads too.
        limit_threads(opt.threads);
        return run(opt);
    } catch (const Error& e) {
        std::cerr << "comicpass: " << flag_prefix(e.setting()) << e.what()
                  << "\n";
        return e.exit_code();
    } catch (const std::bad_alloc&) {
        std::cerr << "comicpass: out of memory\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "comicpass: internal error: " << e.what() << "\n";
        return 1;
    }
}

} // namespace comicpass
