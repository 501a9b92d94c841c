// comicpass: the command line. Each flag is a thin adapter around one library
// call; errors from anywhere below arrive here as comicpass::Error.
#include "cli.h"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <thread>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <OpenColorIO/OpenColorIO.h>
#include <OpenEXR/OpenEXRConfig.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <comicpass/batch.h>
#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/frame_writer.h>
#include <comicpass/gbuffer_reader.h>
#include <comicpass/plan.h>

namespace comicpass {

using OIIO::Strutil::fmt::format;
namespace Strutil = OIIO::Strutil;

namespace {

struct Options {
    std::string input;
    std::string output;
    std::string passes;
    std::vector<std::string> sets;
    std::vector<std::string> looks;
    std::string renderer;
    std::vector<std::string> aovs;
    int threads = 0;
    std::string data_type = "half";
    std::string compression = "zip";
    bool keep_layers = false;
    bool masks = false;
    int frame = -1;
    std::string frames;
    bool frames_clamp = false;
    int jobs = 0;
    bool keep_going = false;
    bool skip_existing = false;
    bool verbose = false;
    size_t max_pixels = GBufferFile::default_max_pixels;
    std::string strips = "auto";
    int strip_rows = 128;
    std::string ocio_config, working_space, param_space, output_space;
    std::string display, view, ocio_look;
    std::vector<std::string> colorspaces;
    bool list_colorspaces = false;
    bool print_ocio_config = false;
    bool print_params_markdown = false;
    bool list_renderers = false;
    bool list_aovs = false;
    bool list_params = false;
    bool print_man = false;
    bool version = false;
    bool quiet = false;
};

std::string
version_text()
{
    return format("comicpass {}\n  OpenImageIO {}\n  OpenEXR {}\n  "
                  "OpenColorIO {}\n",
                  COMICPASS_VERSION, OIIO_VERSION_STRING,
                  OPENEXR_VERSION_STRING, OCIO_NAMESPACE::GetVersion());
}

// One row per parameter, from the one table.
std::string
params_text()
{
    const auto& defs = all_param_defs();
    size_t wk = 3, wt = 4, wd = 7, wr = 5;
    for (const ParamDef& d : defs) {
        wk = std::max(wk, d.key.size());
        wt = std::max(wt, std::string(d.type_name()).size());
        wd = std::max(wd, d.format(d.default_value).size());
        wr = std::max(wr, d.range_text().size());
    }
    std::string out = format("{:<{}}  {:<{}}  {:<{}}  {:<{}}  {}\n", "KEY", wk,
                             "TYPE", wt, "DEFAULT", wd, "RANGE", wr, "DOC");
    for (const ParamDef& d : defs)
        out += format("{:<{}}  {:<{}}  {:<{}}  {:<{}}  {}\n", d.key, wk,
                      d.type_name(), wt, d.format(d.default_value), wd,
                      d.range_text(), wr, d.doc);
    return out;
}

// The README's parameter reference, generated from the same table.
std::string
params_markdown()
{
    std::string out = "| parameter | type | default | range | description |\n"
                      "| --- | --- | --- | --- | --- |\n";
    for (const ParamDef& d : all_param_defs())
        out += format("| `{}` | {} | `{}` | {} | {} |\n", d.key, d.type_name(),
                      d.format(d.default_value),
                      Strutil::replace(d.range_text(), "|", "\\|", true), d.doc);
    return out;
}

// Every renderer preset: the AOVs looked for, their spaces, how to enable.
std::string
renderers_text()
{
    std::string out;
    for (const RendererPreset& p : renderer_presets()) {
        out += format("{}: {}\n", p.name, p.description);
        for (const RoleSource& src : p.roles) {
            std::vector<std::string> names;
            for (const AovCandidate& c : src.candidates) {
                std::string n = c.layer.empty() ? "<root>" : c.layer;
                if (!c.components.empty())
                    n += "." + Strutil::join(c.components, "/");
                if (src.role == Role::Position || src.role == Role::Normal)
                    n += format(" ({} space)", space_name(c.space));
                names.push_back(n);
            }
            out += format("  {:<15} {}\n  {:<15} to fix: {}\n", role_name(src.role),
                          Strutil::join(names, ", "), "", src.enable_hint);
        }
    }
    return out;
}

std::string
passes_text()
{
    std::string out;
    for (const PassInfo& p : pass_registry())
        out += format("  {:<10} {}\n", p.name, p.summary);
    return out;
}

std::string
aovs_text(const GBufferFile& file, const AovMapping& mapping)
{
    std::string out = format("file: {}\n", file.name());
    out += format("renderer: {} ({}) - {}\n", mapping.preset->name,
                  mapping.auto_detected ? "auto-detected"
                                        : "forced by --renderer",
                  mapping.preset->description);
    out += "roles:\n";
    for (Role role : all_roles()) {
        const auto& b = mapping[role];
        if (!b) {
            const std::string& why = mapping.problems[int(role)];
            out += format("  {:<15} -  (not found{})\n", role_name(role),
                          why.empty() ? "" : ": " + why);
            continue;
        }
        std::vector<std::string> comps;
        for (int ch : b->channels)
            comps.push_back(file.channels()[size_t(ch)].name);
        std::string space;
        if (role == Role::Position || role == Role::Normal)
            space = format("  [{} space]", space_name(b->space));
        out += format("  {:<15} {}{}{}\n", role_name(role),
                      Strutil::join(comps, ", "), space,
                      b->overridden ? "  (--aov)" : "");
    }
    out += "layers:\n";
    for (const std::string& layer : file.layers()) {
        std::vector<std::string> comps;
        std::string type;
        for (const ChannelInfo& c : file.channels())
            if (c.layer == layer) {
                comps.push_back(c.component);
                type = c.format.c_str();
            }
        out += format("  {:<28} {}  ({})\n",
                      layer.empty() ? "<root>" : layer,
                      Strutil::join(comps, ", "), type);
    }
    return out;
}

// The man page, generated from the same tables as --help.
std::string
man_text()
{
    std::string out;
    auto esc = [](std::string s) {
        s = Strutil::replace(s, "\\", "\\e", true);
        s = Strutil::replace(s, "-", "\\-", true);
        return s;
    };
    out += ".\\\" Generated by `comicpass --print-man`; do not edit.\n";
    out += format(".TH COMICPASS 1 \"\" \"comicpass {}\" \"User Commands\"\n",
                  COMICPASS_VERSION);
    out += ".SH NAME\ncomicpass \\- comic\\-book compositing filter for "
           "multi\\-layer OpenEXR G\\-buffers\n";
    out += ".SH SYNOPSIS\n.B comicpass\n[\\fIOPTIONS\\fR] \\fIINPUT\\fR "
           "\\fB\\-o\\fR \\fIOUTPUT\\fR\n.br\n.B comicpass \\-\\-list\\-aovs "
           "\\fIINPUT\\fR\n.br\n.B comicpass \\-\\-list\\-params\n";
    out += ".SH DESCRIPTION\nReads the G\\-buffer a renderer wrote (position, "
           "normal, UV, depth, albedo, light passes, IDs) and composites a "
           "comic\\-book frame from it: flat colour, outlines, hatching and "
           "dots. INPUT may be \\fB\\-\\fR for standard input and OUTPUT "
           "\\fB\\-\\fR for standard output (EXR), so comicpass can sit in a "
           "pipe.\n";
    out += ".SH OPTIONS\n";
    struct Opt {
        const char* flag;
        const char* doc;
    };
    const Opt opts[] = {
        { "-o, --output FILE", "Output image; the extension picks the format "
                               "(.exr, .png, .jpg, .tif); - is EXR on stdout." },
        { "--passes LIST", "Comma-separated passes to run." },
        { "--set KEY=VALUE", "Set a parameter (repeatable); see PARAMETERS." },
        { "--look NAME|FILE", "Apply a built-in look or a TOML look file "
                              "(repeatable, applied in order, before --set)." },
        { "--renderer NAME", "Force a renderer preset instead of detecting it." },
        { "--aov ROLE=LAYER", "Map a role to a layer of the file (repeatable)." },
        { "--threads N", "Threads per frame; 0 uses every core." },
        { "--data-type half|float", "EXR channel type of R, G, B, A." },
        { "--compression NAME", "EXR compression (zip, piz, dwaa, none ...)." },
        { "--keep-layers", "EXR: also copy every input layer and the input "
                           "metadata." },
        { "--masks", "EXR: add a float channel masks.<pass> per pass." },
        { "--frame N", "Frame number of a single input, for time-varying "
                       "parameters; default the trailing digits of its name." },
        { "--frames LIST", "Frames of a sequence, oiiotool style: 1-100, "
                           "1-100x2, 1,5,10-20, 100-1. INPUT and OUTPUT are "
                           "patterns: render.####.exr (# is 4 digits, @ is 1), "
                           "render.%04d.exr, or render.1-100#.exr." },
        { "--frames-clamp", "Drop requested frames past either end of the "
                            "sequence instead of failing (farm chunks that "
                            "overshoot)." },
        { "--jobs N", "Frames processed at once; default one per core for "
                      "sequences. --threads is per frame." },
        { "--keep-going", "Report a bad frame and render the others; exit 1 "
                          "at the end with a summary naming the failed frames." },
        { "--skip-existing", "Leave frames whose output already exists (outputs "
                             "are written atomically, so they are complete)." },
        { "-v, --verbose", "Per-frame times and per-pass timings." },
        { "--max-pixels N", "Refuse inputs whose data window has more pixels." },
        { "--strips auto|always|never", "Stream the frame in strips of rows, so "
                                        "memory does not grow with the frame; auto "
                                        "streams frames of 4K and larger. The image "
                                        "is the same either way." },
        { "--strip-rows N", "Rows per strip when streaming (rounded up to 16)." },
        { "--ocio-config FILE", "OpenColorIO config; default $OCIO, else the "
                                "embedded config (Linear Rec.709, ACEScg, "
                                "ACES2065-1, sRGB and Rec.1886 displays)." },
        { "--working-space NAME", "Colour space the passes work in; default "
                                  "the scene_linear role." },
        { "--colorspace ROLE=NAME", "Input colour space of a colour role "
                                    "(albedo, beauty, diffuse_light, "
                                    "specular_light, specular_color); default "
                                    "the file's oiio:ColorSpace, else "
                                    "scene_linear. Data passes are never "
                                    "converted." },
        { "--param-colorspace NAME", "Space colour parameters are given in; "
                                     "default the color_picking role (sRGB)." },
        { "--output-space NAME", "EXR output colour space; default the working "
                                 "space." },
        { "--display NAME", "OCIO display for PNG, JPEG and TIFF; default the "
                            "config's." },
        { "--view NAME", "OCIO view; default the display's." },
        { "--ocio-look NAMES", "OCIO look(s) applied before the view." },
        { "--list-colorspaces", "Print the config in use and why, its colour "
                                "spaces, roles, displays, views and looks." },
        { "--list-aovs", "Print the detected renderer, the role mapping and "
                         "every layer of INPUT." },
        { "--list-params", "Print every parameter with its default, range "
                           "and doc." },
        { "--list-renderers", "Print every renderer preset: the AOV names looked "
                              "for, their coordinate spaces and how to enable "
                              "them." },
        { "-q, --quiet", "Print nothing but errors." },
        { "--version", "Print the versions of comicpass and its libraries." },
        { "-h, --help", "Print the help." },
    };
    for (const Opt& o : opts)
        out += format(".TP\n.B {}\n{}\n", esc(o.flag), esc(o.doc));
    out += ".SH PASSES\n";
    for (const PassInfo& p : pass_registry())
        out += format(".TP\n.B {}\n{}\n", esc(p.name), esc(p.summary));
    out += ".SH PARAMETERS\nSet with \\fB\\-\\-set KEY=VALUE\\fR or in a look "
           "file.\n";
    for (const ParamDef& d : all_param_defs())
        out += format(".TP\n.B {}\n({}, default {}, range {}) {}\n",
                      esc(d.key), d.type_name(), esc(d.format(d.default_value)),
                      esc(d.range_text()), esc(d.doc));
    out += ".SH LOOKS\nBuilt-in looks: "
           + esc(Strutil::join(builtin_look_names(), ", "))
           + ". A look file is TOML whose keys are parameter keys, "
             "for example:\n.PP\n.nf\n[outline]\nradius = 2\n.fi\n";
    out += ".SH EXIT STATUS\n.TP\n0\nSuccess.\n.TP\n1\nInput, processing or "
           "output error.\n.TP\n2\nUsage error: bad option, parameter, "
           "look or name.\n.TP\n130, 143\nInterrupted by SIGINT or SIGTERM.\n";
    out += ".SH ENVIRONMENT\n.TP\n.B OCIO\nOpenColorIO config used when "
           "\\fB\\-\\-ocio\\-config\\fR is not given.\n.TP\n"
           ".B OPENIMAGEIO_THREADS\nDefault thread count of OpenImageIO.\n";
    out += ".SH EXAMPLES\n.nf\n"
           "# One frame to PNG.\n"
           "comicpass render.0042.exr \\-o comic.0042.png\n"
           "# A sequence to EXR with masks.\n"
           "comicpass render.####.exr \\-\\-frames 1\\-240 \\-\\-masks \\-o comic.####.exr\n"
           "# In a pipe.\n"
           "comicpass \\- \\-o \\- < render.exr > comic.exr\n"
           "# With a studio OCIO config.\n"
           "OCIO=/studio/config.ocio comicpass render.exr \\-\\-display sRGB \\-\\-view Filmic \\-o comic.png\n"
           "# With a look file.\n"
           "comicpass render.exr \\-\\-look mylook.toml \\-o comic.png\n"
           "# Overriding an AOV name.\n"
           "comicpass render.exr \\-\\-aov albedo=ViewLayer.Combined \\-o comic.png\n"
           "# What the file holds.\n"
           "comicpass \\-\\-list\\-aovs render.exr\n.fi\n";
    out += ".SH SEE ALSO\n.BR oiiotool (1),\n.BR exrheader (1)\n";
    return out;
}

// Progress on stderr: a bar on a terminal, one line per frame otherwise
// (farm logs), nothing with --quiet.
class Progress {
public:
    Progress(int total, bool quiet, bool verbose)
        : m_total(total)
        , m_quiet(quiet)
        , m_verbose(verbose)
        , m_tty(::isatty(STDERR_FILENO))
        , m_start(std::chrono::steady_clock::now())
    {
    }
    void done(const FrameJob& job, const FrameReport& r, int n)
    {
        if (m_quiet)
            return;
        if (m_tty && !m_verbose)
            return bar(n);
        std::string line = format("comicpass: [{}/{}] frame {}: wrote {} ({:.2f} s)", n,
                                  m_total, job.frame, job.output, r.seconds);
        if (m_verbose)
            for (const auto& [pass, secs] : r.pass_seconds)
                line += format(" {} {:.3f}s", pass, secs);
        print(line);
    }
    void skipped(const FrameJob& job, int n)
    {
        if (m_quiet)
            return;
        if (m_tty && !m_verbose)
            return bar(n);
        print(format("comicpass: [{}/{}] frame {}: {} exists, skipped", n, m_total, job.frame,
                     job.output));
    }
    void failed(const FrameJob&, const std::string& error, int n)
    {
        // Errors are printed even with --quiet.
        print("comicpass: " + error);
        if (m_tty && !m_quiet && !m_verbose)
            bar(n);
    }
    void finish()
    {
        if (m_tty && m_drawn)
            std::cerr << "\n";
    }

private:
    void print(const std::string& line)
    {
        if (m_tty && m_drawn)
            std::cerr << "\r\033[K";
        std::cerr << line << "\n";
        m_drawn = false;
    }
    void bar(int n)
    {
        double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
        double fps = secs > 0 ? n / secs : 0;
        int eta = fps > 0 ? int((m_total - n) / fps + 0.5) : 0;
        const int width = 30;
        int fill = m_total ? width * n / m_total : width;
        std::cerr << format("\rcomicpass: [{}{}] {}/{} frames  {:.2f} fps  ETA {}:{:02d}",
                            std::string(size_t(fill), '='), std::string(size_t(width - fill), ' '),
                            n, m_total, fps, eta / 60, eta % 60)
                  << std::flush;
        m_drawn = true;
    }
    int m_total;
    bool m_quiet, m_verbose, m_tty, m_drawn = false;
    std::chrono::steady_clock::time_point m_start;
};

void
on_signal(int sig)
{
    // Only async-signal-safe calls: unlink and _exit.
    remove_temp_files();
    ::_exit(128 + sig);
}

std::pair<std::string, std::string>
split_assignment(const std::string& text, const char* flag)
{
    size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0)
        fail(ErrorKind::Usage, "{} {}: expected KEY=VALUE", flag, text);
    return { Strutil::strip(text.substr(0, eq)), text.substr(eq + 1) };
}


// The flag that carries a library setting, as the start of a message:
// "--passes: ", "--aov albedo=X: ".
std::string
flag_prefix(const Setting& setting)
{
    if (setting.empty())
        return "";
    const std::string flag = setting.key == "output" ? "-o" : "--" + setting.key;
    return setting.value.empty() ? flag + ": " : flag + " " + setting.value + ": ";
}

int
run(const Options& opt)
{
    if (opt.version) {
        std::cout << version_text();
        return 0;
    }
    if (opt.list_params) {
        std::cout << params_text();
        return 0;
    }
    if (opt.print_man) {
        std::cout << man_text();
        return 0;
    }
    if (opt.print_params_markdown) {
        std::cout << params_markdown();
        return 0;
    }
    if (opt.list_renderers) {
        std::cout << renderers_text();
        return 0;
    }
    if (opt.print_ocio_config) {
        std::cout << embedded_ocio_config();
        return 0;
    }

    // Colour management first: a bad colour-space name is a usage error
    // before any file is opened.
    ColorOptions color_options;
    color_options.config_path = opt.ocio_config;
    color_options.working_space = opt.working_space;
    color_options.param_space = opt.param_space;
    color_options.output_space = opt.output_space;
    color_options.display = opt.display;
    color_options.view = opt.view;
    color_options.look = opt.ocio_look;
    for (const std::string& a : opt.colorspaces) {
        auto [role_text, space] = split_assignment(a, "--colorspace");
        std::optional<Role> role = role_from_name(role_text);
        if (!role || !role_is_color(*role)) {
            std::vector<Role> colour_roles;
            for (Role r : all_roles())
                if (role_is_color(r))
                    colour_roles.push_back(r);
            fail(ErrorKind::Usage, "--colorspace {}: '{}' is not a colour role "
                                   "(data passes are never colour converted); "
                                   "expected one of: {}",
                 a, role_text, role_list(colour_roles));
        }
        color_options.input_spaces.emplace_back(*role, space);
    }
    const ColorManagement color(color_options);
    if (opt.list_colorspaces) {
        std::cout << color.describe();
        return 0;
    }

    // Parameters: defaults, then looks in order, then --set in order.
    ParamSet params(all_param_defs());
    std::vector<std::string> passes = Plan::default_passes();
    for (const std::string& look : opt.looks)
        apply_look(look, params, &passes);
    for (const std::string& s : opt.sets) {
        auto [key, value] = split_assignment(s, "--set");
        params.set(key, value, "--set " + s);
    }
    if (!opt.passes.empty())
        passes = Strutil::splits(opt.passes, ",");
    const Plan plan(passes, params);

    MappingOptions mapping_options;
    mapping_options.renderer = opt.renderer;
    for (const std::string& a : opt.aovs) {
        auto [role_text, layer] = split_assignment(a, "--aov");
        std::optional<Role> role = role_from_name(role_text);
        if (!role)
            fail(ErrorKind::Usage, "--aov {}: unknown role '{}'; expected one "
                                   "of: {}",
                 a, role_text, role_list(all_roles()));
        mapping_options.overrides.emplace_back(*role, layer);
    }

    if (opt.input.empty())
        fail(ErrorKind::Usage, "no INPUT given; expected an EXR file or - "
                               "for stdin (see --help)");
    if (opt.list_aovs) {
        GBufferFile file = GBufferFile::open(opt.input, opt.max_pixels);
        std::cout << aovs_text(file, file.map_aovs(mapping_options));
        return 0;
    }
    if (opt.output.empty())
        fail(ErrorKind::Usage, "no output given; expected -o FILE (.exr, "
                               ".png, .jpg, .tif) or -o - for stdout");

    // Each distinct fallback once, however many frames report it.
    const WarningList warnings([quiet = opt.quiet](const std::string& line) {
        if (!quiet)
            std::cerr << "comicpass: warning: " << line << "\n";
    });
    RenderSettings settings;
    settings.plan = &plan;
    settings.warnings = &warnings;
    settings.mapping = mapping_options;
    settings.max_pixels = opt.max_pixels;
    settings.strips = opt.strips == "always" ? StripMode::Always
                      : opt.strips == "never" ? StripMode::Never
                                              : StripMode::Auto;
    settings.strip_rows = opt.strip_rows;
    settings.output.data_type = opt.data_type == "float" ? OIIO::TypeFloat : OIIO::TypeHalf;
    settings.output.compression = opt.compression;
    settings.output.keep_layers = opt.keep_layers;
    settings.output.masks = opt.masks;

    // Frames to render. Everything about them is checked before any pixel
    // is decoded.
    const bool sequence = opt.input != "-"
                          && (is_sequence_pattern(opt.input) || !opt.frames.empty());
    std::vector<FrameJob> jobs;
    if (sequence) {
        jobs = expand_sequence(opt.input, opt.output, opt.frames, opt.frames_clamp,
                               opt.keep_going);
    } else {
        int frame = opt.frame >= 0 ? opt.frame
                    : opt.input == "-" ? 1
                                       : frame_number_from_name(opt.input);
        jobs.push_back({ frame, opt.input, opt.output });
    }
    for (const FrameJob& job : jobs)
        check_output_path(job.output, job.input, settings.output);

    // Threads: CUE_THREADS on OpenCue hosts, else OpenImageIO's pool size
    // (which follows OPENIMAGEIO_THREADS). Frames in flight share them.
    int total = OIIO::get_int_attribute("threads", int(std::thread::hardware_concurrency()));
    if (const char* cue = std::getenv("CUE_THREADS"))
        total = std::max(1, std::atoi(cue));
    int nframes = int(jobs.size());
    int parallel = opt.jobs > 0 ? opt.jobs : std::min(nframes, std::max(1, total));
    parallel = std::max(1, std::min(parallel, nframes));
    settings.threads = opt.threads > 0 ? opt.threads : std::max(1, total / parallel);

    if (!sequence) {
        FrameReport report = render_frame(settings, color, jobs[0]);
        if (!opt.quiet && jobs[0].output != "-") {
            std::cerr << "comicpass: wrote " << jobs[0].output;
            if (opt.verbose)
                std::cerr << format(" in {:.3f} s ({})", report.seconds,
                                    report.strips ? "streamed in strips" : "whole frame");
            std::cerr << "\n";
            if (opt.verbose)
                std::cerr << format("comicpass:   decode   {:.3f} s (wall)\n"
                                    "comicpass:   write    {:.3f} s (wall, waiting for the "
                                    "writer)\n",
                                    report.decode_seconds, report.write_wait_seconds);
            if (opt.verbose)
                for (const auto& [pass, secs] : report.pass_seconds)
                    std::cerr << format("comicpass:   {:<8} {:.3f} s ({})\n", pass, secs,
                                        pass == "prepare" ? "serial" : "thread time");
        }
        return 0;
    }

    Progress progress(nframes, opt.quiet, opt.verbose);
    BatchObserver observer;
    observer.frame_done = [&](const FrameJob& job, const FrameReport& r, int n, int) {
        progress.done(job, r, n);
    };
    observer.frame_skipped = [&](const FrameJob& job, int n, int) { progress.skipped(job, n); };
    observer.frame_failed = [&](const FrameJob& job, const std::string& error, int n, int) {
        progress.failed(job, error, n);
    };
    BatchOptions batch;
    batch.jobs = parallel;
    batch.keep_going = opt.keep_going;
    batch.skip_existing = opt.skip_existing;
    BatchResult result = run_batch(settings, color, jobs, batch, observer);
    progress.finish();
    std::string summary = format("comicpass: {} frame{}: {} done, {} skipped, {} failed",
                                 nframes, nframes == 1 ? "" : "s", result.done,
                                 result.skipped, result.failed);
    if (result.failed) {
        std::vector<std::string> list;
        for (int f : result.failed_frames)
            list.push_back(std::to_string(f));
        summary += " (frames " + Strutil::join(list, ", ") + ")";
    }
    int not_started = nframes - result.done - result.skipped - result.failed;
    if (not_started > 0)
        summary += format(", {} not started after the first failure", not_started);
    if (!opt.quiet || result.failed)
        std::cerr << summary << "\n";
    return result.failed ? 1 : 0;
}

}  // namespace

int
run_cli(int argc, char** argv)
{
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);

    Options opt;
    CLI::App app { "comicpass: comic-book frames from multi-layer EXR "
                   "G-buffers",
                   "comicpass" };
    app.add_option("input", opt.input, "Input EXR G-buffer, or - for stdin");
    app.add_option("-o,--output", opt.output,
                   "Output image (.exr .png .jpg .tif), or - for EXR on stdout");
    app.add_option("--passes", opt.passes, "Comma-separated passes to run");
    // Repeatable options take one value per occurrence, as in oiiotool:
    // `--look paper in.exr` must not read in.exr as a second look.
    app.add_option("--set", opt.sets, "Set a parameter: KEY=VALUE (repeatable)")
        ->allow_extra_args(false);
    app.add_option("--look", opt.looks,
                   "Built-in look (" + Strutil::join(builtin_look_names(), ", ")
                       + ") or TOML look file (repeatable)")
        ->allow_extra_args(false);
    app.add_option("--renderer", opt.renderer,
                   "Force a renderer preset instead of auto-detection");
    app.add_option("--aov", opt.aovs, "Map ROLE=LAYER (repeatable)")->allow_extra_args(false);
    app.add_option("--threads", opt.threads, "Threads per frame (0 = all cores)")
        ->check(CLI::Range(0, 1024));
    app.add_option("--data-type", opt.data_type, "EXR channel type")
        ->check(CLI::IsMember({ "half", "float" }));
    app.add_option("--compression", opt.compression,
                   "EXR compression (zip, piz, dwaa, none ...)");
    app.add_flag("--keep-layers", opt.keep_layers,
                 "EXR: also copy the input layers and metadata");
    app.add_flag("--masks", opt.masks, "EXR: add masks.<pass> channels");
    app.add_option("--frame", opt.frame,
                   "Frame number of a single input (default: from its name)");
    app.add_option("--frames", opt.frames,
                   "Frames of a sequence: 1-100, 1-100x2, 1,5,10-20, 100-1");
    app.add_flag("--frames-clamp", opt.frames_clamp,
                 "Drop requested frames past either end of the sequence");
    app.add_option("--jobs", opt.jobs, "Frames processed at once (default: by cores)")
        ->check(CLI::Range(1, 256));
    app.add_flag("--keep-going", opt.keep_going,
                 "Report bad frames and render the others (exit 1 at the end)");
    app.add_flag("--skip-existing", opt.skip_existing,
                 "Leave frames whose output exists (resume after a crash)");
    app.add_flag("-v,--verbose", opt.verbose, "Per-frame and per-pass timings");
    app.add_option("--max-pixels", opt.max_pixels,
                   "Refuse inputs with more data-window pixels than this");
    app.add_option("--strips", opt.strips,
                   "Stream in strips of rows: auto (4K and larger), always, never")
        ->check(CLI::IsMember({ "auto", "always", "never" }));
    app.add_option("--strip-rows", opt.strip_rows, "Rows per strip when streaming")
        ->check(CLI::Range(16, 65536));
    app.add_option("--ocio-config", opt.ocio_config,
                   "OpenColorIO config (default: $OCIO, else the embedded one)");
    app.add_option("--working-space", opt.working_space,
                   "Colour space the passes work in (default: scene_linear)");
    app.add_option("--colorspace", opt.colorspaces,
                   "Input colour space of a colour role: ROLE=SPACE (repeatable)")
        ->allow_extra_args(false);
    app.add_option("--param-colorspace", opt.param_space,
                   "Space of colour parameters (default: color_picking role, sRGB)");
    app.add_option("--output-space", opt.output_space,
                   "EXR output colour space (default: the working space)");
    app.add_option("--display", opt.display, "OCIO display for PNG/JPEG/TIFF");
    app.add_option("--view", opt.view, "OCIO view for PNG/JPEG/TIFF");
    app.add_option("--ocio-look", opt.ocio_look, "OCIO look(s) applied before the view");
    app.add_flag("--list-colorspaces", opt.list_colorspaces,
                 "Print the config's spaces, roles, displays, views and looks");
    app.add_flag("--print-ocio-config", opt.print_ocio_config,
                 "Print the embedded default OCIO config")
        ->group("");
    app.add_flag("--list-aovs", opt.list_aovs,
                 "Print the renderer, role mapping and layers of INPUT");
    app.add_flag("--list-params", opt.list_params,
                 "Print every parameter with default, range and doc");
    app.add_flag("--print-man", opt.print_man, "Print the man page (roff)")
        ->group("");
    app.add_flag("--print-params-markdown", opt.print_params_markdown,
                 "Print the parameter table as Markdown")
        ->group("");
    app.add_flag("--list-renderers", opt.list_renderers,
                 "Print every renderer preset: AOV names, spaces, how to enable them");
    app.add_flag("-q,--quiet", opt.quiet, "Print nothing but errors");
    app.add_flag("--version", opt.version, "Print versions and exit");
    app.footer("Passes:\n" + passes_text() + "\nParameters:\n" + params_text()
               + "\nExit codes: 0 success, 1 input/processing/output error, 2 "
                 "usage error.");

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
        if (opt.threads > 0) {
            OIIO::attribute("threads", opt.threads);
            OIIO::attribute("exr_threads", opt.threads);
        }
        return run(opt);
    } catch (const Error& e) {
        std::cerr << "comicpass: " << flag_prefix(e.setting()) << e.what() << "\n";
        return e.exit_code();
    } catch (const std::bad_alloc&) {
        std::cerr << "comicpass: out of memory\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "comicpass: internal error: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace comicpass
