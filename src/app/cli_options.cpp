// comicpass: the command line's option table.
#include "app/cli_options.h"

#include "app/cli_text.h"

#include <set>

#include <fmt/format.h>

#include <comicpass/error.h>
#include <comicpass/params.h>
#include <comicpass/render.h>

#include "util/text.h"

namespace comicpass {

using fmt::format;

// A declaration table, one entry per option: longer than a function is held
// to, as the one place each option is declared.
const std::vector<OptionDef>& option_table()
{
    using O = Options;
    using R = RenderSettings;
    using Out = OutputOptions;
    using C = ColorOptions;
    using B = BatchOptions;
    static const std::vector<OptionDef> table = {
        {"", "INPUT",
         "Input EXR G-buffer, a frame-sequence pattern, or - for stdin.",
         &field<&O::input>},
        {"-o,--output", "FILE",
         "Output image; the extension picks the format (.exr, .png, .jpg, "
         ".tif, or .svg and .pdf: the lines as vector strokes over the "
         "rest of the frame); - is EXR on stdout.",
         &field<&O::output>},
        {"--passes", "LIST", "Comma-separated passes to run (see PASSES).",
         &field<&O::passes>},
        {"--set", "KEY=VALUE", "Set a parameter (repeatable); see PARAMETERS.",
         &field<&O::sets>},
        {"--set-for",
         "SELECTOR KEY=VALUE",
         "Set a parameter (or passes=LIST) for some objects only "
         "(repeatable): SELECTOR is object:NAME, material:NAME or "
         "asset:NAME, by Cryptomatte name, glob patterns allowed (object:"
         "'pole.*'); see OBJECT LOOKS.",
         &field<&O::set_for>,
         {},
         0,
         0,
         false,
         2},
        {"--look", "NAME|FILE",
         "Apply a built-in look (" + text::join(builtin_look_names(), ", ") +
             ") or a TOML look file (repeatable, applied in order, before "
             "--set).",
         &field<&O::looks>},
        {"--renderer", "NAME",
         "Force a renderer preset instead of detecting it.",
         &field<&O::render, &R::mapping, &MappingOptions::renderer>},
        {"--aov", "ROLE=LAYER",
         "Map a role to a layer of the file (repeatable).", &field<&O::aovs>},
        {"--views", "NAMES",
         "Multi-view (stereo) files: the views to render, comma-separated; "
         "default every view, into one multi-part EXR with a part per view, "
         "or one file per view when the output name has %V (view name) or "
         "%v (its first letter).",
         &field<&O::views>},
        {"--threads",
         "N",
         "Threads per frame; 0 uses every core.",
         &field<&O::threads>,
         {},
         0,
         1024},
        {"--data-type",
         "half|float",
         "EXR channel type of R, G, B, A.",
         &field<&O::render, &R::output, &Out::data_type>,
         {"half", "float"}},
        {"--compression", "NAME",
         "EXR compression: none, rle, zip, zips, piz, pxr24, b44, b44a, "
         "dwaa, dwab; zip:1-9 sets the ZIP level, dwaa:45 the DWA quality.",
         &field<&O::render, &R::output, &Out::compression>},
        {"--bits",
         "8|16",
         "PNG and TIFF bits per sample; default 8 for PNG, 16 for TIFF (JPEG "
         "is 8).",
         &field<&O::render, &R::output, &Out::display_bits>,
         {"8", "16"}},
        {"--quality",
         "N",
         "JPEG quality.",
         &field<&O::render, &R::output, &Out::jpeg_quality>,
         {},
         1,
         100},
        {"--keep-layers", "",
         "EXR: also copy every input layer and the input metadata.",
         &field<&O::render, &R::output, &Out::keep_layers>},
        {"--masks", "", "EXR: add a float channel masks.<pass> per pass.",
         &field<&O::render, &R::output, &Out::masks>},
        {"--frame", "N",
         "Frame number of a single input, for time-varying parameters; default "
         "the "
         "trailing digits of its name.",
         &field<&O::frame>},
        {"--frames", "LIST",
         "Frames of a sequence, oiiotool style: 1-100, 1-100x2, 1,5,10-20, "
         "100-1. INPUT "
         "and OUTPUT are patterns: render.####.exr (# is 4 digits, @ is 1), "
         "render.%04d.exr, or render.1-100#.exr.",
         &field<&O::frames>},
        {"--frames-clamp", "",
         "Drop requested frames past either end of the sequence instead of "
         "failing (farm "
         "chunks that overshoot).",
         &field<&O::frames_clamp>},
        {"--jobs",
         "N",
         "Frames processed at once; default one per core for sequences. "
         "--threads is per "
         "frame.",
         &field<&O::jobs>,
         {},
         1,
         256},
        {"--keep-going", "",
         "Report a bad frame and render the others; exit 1 at the end with a "
         "summary "
         "naming the failed frames.",
         &field<&O::batch, &B::keep_going>},
        {"--skip-existing", "",
         "Leave frames whose output already exists (outputs are written "
         "atomically, so "
         "they are complete).",
         &field<&O::batch, &B::skip_existing>},
        {"--no-sync",
         "",
         "Do not wait for each finished output to reach the disk (fsync) "
         "before moving it into place: for scratch disks, where a crash may "
         "lose frames.",
         &field<&O::render, &R::output, &Out::sync>,
         {},
         0,
         0,
         false,
         1,
         true},
        {"-v,--verbose", "", "Per-frame times and per-pass timings.",
         &field<&O::verbose>},
        {"--max-pixels", "N",
         "Refuse inputs whose data or display window has more pixels.",
         &field<&O::render, &R::max_pixels>},
        {"--strips",
         "auto|always|never",
         "Stream the frame in strips of rows, decoded beside the passes, so "
         "memory does not grow with the frame; auto streams frames of more "
         "than 256 rows. The image is the same either way.",
         &field<&O::render, &R::strips>,
         {"auto", "always", "never"}},
        {"--strip-rows",
         "N",
         "Rows per strip when streaming (rounded up to 16).",
         &field<&O::render, &R::strip_rows>,
         {},
         16,
         65536},
        {"--ocio-config", "FILE",
         "OpenColorIO config; default $OCIO, else the embedded config (Linear "
         "Rec.709, "
         "ACEScg, ACES2065-1, sRGB and Rec.1886 displays).",
         &field<&O::color, &C::config_path>},
        {"--working-space", "NAME",
         "Colour space the passes work in; default the scene_linear role.",
         &field<&O::color, &C::working_space>},
        {"--colorspace", "ROLE=NAME",
         "Input colour space of a colour role (albedo, beauty, diffuse_light, "
         "specular_light, specular_color); default the file's oiio:ColorSpace, "
         "else "
         "scene_linear. Data passes are never converted.",
         &field<&O::colorspaces>},
        {"--param-colorspace", "NAME",
         "Space colour parameters are given in; default the color_picking role "
         "(sRGB).",
         &field<&O::color, &C::param_space>},
        {"--output-space", "NAME",
         "EXR output colour space; default the working space.",
         &field<&O::color, &C::output_space>},
        {"--display", "NAME",
         "OCIO display for PNG, JPEG and TIFF; default the config's.",
         &field<&O::color, &C::display>},
        {"--view", "NAME", "OCIO view; default the display's.",
         &field<&O::color, &C::view>},
        {"--ocio-look", "NAMES", "OCIO look(s) applied before the view.",
         &field<&O::color, &C::look>},
        {"--list-colorspaces", "",
         "Print the config in use and why, its colour spaces, roles, displays, "
         "views and "
         "looks.",
         &field<&O::list_colorspaces>},
        {"--list-aovs", "",
         "Print the detected renderer, the role mapping and every layer of "
         "INPUT.",
         &field<&O::list_aovs>},
        {"--list-params", "",
         "Print every parameter with its default, range and doc; with "
         "--look or --set, the value they give and where it came from.",
         &field<&O::list_params>},
        {"--json", "",
         "With a --list-* option: print the listing as JSON "
         "(docs/JSON.md) for pipelines.",
         &field<&O::json>},
        {"--list-renderers", "",
         "Print every renderer preset: the AOV names looked for, their "
         "coordinate spaces "
         "and how to enable them.",
         &field<&O::list_renderers>},
        {"-q,--quiet", "", "Print nothing but errors.", &field<&O::quiet>},
        {"--version", "", "Print the versions of comicpass and its libraries.",
         &field<&O::version>},
        {"--print-ocio-config",
         "",
         "Print the embedded default OCIO config.",
         &field<&O::print_ocio_config>,
         {},
         0,
         0,
         true},
        {"--print-completion",
         "bash|zsh",
         "Print the shell's completion script, generated from the option "
         "and parameter tables (cmake --install puts both in place).",
         &field<&O::print_completion>,
         {"bash", "zsh"}},
        {"--print-man",
         "",
         "Print the man page (roff).",
         &field<&O::print_man>,
         {},
         0,
         0,
         true},
        {"--print-params-markdown",
         "",
         "Print the parameter table as Markdown.",
         &field<&O::print_params_markdown>,
         {},
         0,
         0,
         true},
    };
    return table;
}

namespace {

// The name a flag is declared under, for CLI11: the positional input has
// none of its own.
std::string cli11_name(const OptionDef& def)
{
    return def.flags.empty() ? text::lower(def.value) : def.flags;
}

// The enum fields an option may set: their values, and their names.
std::vector<SampleType> every_value(SampleType)
{
    return {SampleType::Uint, SampleType::Half, SampleType::Float};
}
std::vector<StripMode> every_value(StripMode)
{
    return {StripMode::Auto, StripMode::Always, StripMode::Never};
}
std::string enum_name(SampleType type) { return sample_type_name(type); }
std::string enum_name(StripMode mode) { return strip_mode_name(mode); }

// An enum's value of `name`, one of the option's choices (CLI11 checked
// it against them before this runs).
template <class Enum> Enum enum_from_name(const std::string& name)
{
    for (Enum value : every_value(Enum{}))
        if (enum_name(value) == name)
            return value;
    fail(ErrorKind::Usage, "{}: not a value this option takes", name);
}

// The default worth showing: a non-empty string, a positive number or an
// enum's name.
std::string default_text(const OptionDef& def, Options& defaults)
{
    return std::visit(
        [&](auto field_of) -> std::string {
            const auto& field = field_of(defaults);
            using Field = std::decay_t<decltype(field)>;
            if constexpr (std::is_same_v<Field, std::string>)
                return field;
            else if constexpr (std::is_enum_v<Field>)
                return enum_name(field);
            else if constexpr (std::is_arithmetic_v<Field> &&
                               !std::is_same_v<Field, bool>)
                return field > 0 ? std::to_string(field) : std::string();
            else
                return std::string();
        },
        def.target);
}

CLI::Option* add_one(CLI::App& app, Options& options, const OptionDef& def)
{
    const std::string name = cli11_name(def);
    const std::string shown_default = default_text(def, options);
    return std::visit(
        [&](auto field_of) -> CLI::Option* {
            auto& field = field_of(options);
            using Field = std::decay_t<decltype(field)>;
            if constexpr (std::is_same_v<Field, bool>) {
                if (def.clears)
                    return app.add_flag_callback(
                        name, [&field] { field = false; }, def.doc);
                return app.add_flag(name, field, def.doc);
            } else if constexpr (std::is_enum_v<Field>) {
                // The choices check runs first: the name is one of them.
                return app
                    .add_option_function<std::string>(
                        name,
                        [&field](const std::string& word) {
                            field = enum_from_name<Field>(word);
                        },
                        def.doc)
                    ->default_str(shown_default);
            } else {
                CLI::Option* opt = app.add_option(name, field, def.doc);
                // Show the library's default where there is one.
                if (!shown_default.empty())
                    opt->capture_default_str();
                // Repeatable options take one value per occurrence, as in
                // oiiotool: `--look paper in.exr` must not read in.exr as a
                // second look.
                if constexpr (std::is_same_v<Field, std::vector<std::string>>)
                    opt->allow_extra_args(false)->type_size(def.values);
                return opt;
            }
        },
        def.target);
}

} // namespace

// CLI11 takes the words after an option as its values even when they are
// options themselves, so `--set-for object:ring -o out.png` would set
// "object:ring -o" and then call out.png unexpected. An option's value
// that is another option's name is reported as the value missing.
CLI::Validator not_an_option(const std::set<std::string>& names,
                             const std::string& value)
{
    return CLI::Validator(
        [&names, value](const std::string& word) {
            const std::string name = word.substr(0, word.find('='));
            if (!names.count(name))
                return std::string();
            return format("{} is missing: found the option {} where {} was "
                          "expected",
                          value, name, value);
        },
        "");
}

void add_options(CLI::App& app, Options& options)
{
    // Every option's spellings, for not_an_option() (kept for the process:
    // the validators outlive this call).
    static const std::set<std::string> names = [] {
        std::set<std::string> all = {"-h", "--help"};
        for (const OptionDef& def : option_table())
            for (const std::string& flag : text::splits(def.flags, ","))
                if (!flag.empty())
                    all.insert(flag);
        return all;
    }();
    for (const OptionDef& def : option_table()) {
        CLI::Option* opt = add_one(app, options, def);
        if (!def.value.empty() && !def.flags.empty())
            opt->type_name(def.value)->check(not_an_option(names, def.value));
        // The value name already lists the choices or says N: the checks'
        // own descriptions would repeat them.
        if (!def.choices.empty())
            opt->check(CLI::IsMember(def.choices).description(""));
        if (def.max > def.min)
            opt->check(CLI::Range(def.min, def.max).description(""));
        if (def.hidden)
            opt->group("");
    }
}

namespace {

// `text` in lines of at most `width` characters, each after `indent`
// spaces but the first (which continues a line already `first` long).
std::string wrapped(const std::string& text, size_t first, size_t indent,
                    size_t width)
{
    std::string out, line;
    size_t at = first;
    for (const std::string& word : text::splits(text, " ")) {
        if (word.empty())
            continue;
        if (!line.empty() && at + line.size() + 1 + word.size() > width) {
            out += line + "\n" + std::string(indent, ' ');
            line.clear();
            at = indent;
        }
        line += (line.empty() ? "" : " ") + word;
    }
    return out + line + "\n";
}

} // namespace

std::string help_text(const std::string& passes)
{
    constexpr size_t width = 80, column = 28;
    Options defaults;
    std::string out =
        "comicpass: comic-book frames from multi-layer EXR G-buffers\n\n"
        "Usage: comicpass INPUT -o OUTPUT [OPTIONS]\n"
        "       comicpass --list-aovs INPUT | --list-params | "
        "--list-renderers\n"
        "\nOptions:\n";
    for (const OptionDef& def : option_table()) {
        if (def.hidden || def.flags.empty())
            continue;
        std::string head = "  " + text::replace(def.flags, ",", ", ");
        if (!def.value.empty())
            head += " " + def.value;
        std::string doc = def.doc;
        if (const std::string value = default_text(def, defaults);
            !value.empty())
            doc += " Default: " + value + ".";
        if (head.size() + 2 > column) // the doc on a line of its own
            out += head + "\n" + std::string(column, ' ') +
                   wrapped(doc, column, column, width);
        else
            out += head + std::string(column - head.size(), ' ') +
                   wrapped(doc, column, column, width);
    }
    out +=
        "  -h, --help" + std::string(column - 12, ' ') + "Print this help.\n";
    out += "\nPasses:\n";
    for (const std::string& line : text::splits(passes, "\n"))
        if (line.size() > 13)
            out += line.substr(0, 13) + wrapped(line.substr(13), 13, 13, width);
    out += "\nParameters: comicpass --list-params, or man comicpass.\n"
           "Exit codes: 0 success, 1 input/processing/output error, 2 usage "
           "error.\n";
    return out;
}

std::string man_options()
{
    const auto esc = roff_escape;
    Options defaults;
    std::string out;
    for (const OptionDef& def : option_table()) {
        if (def.hidden || def.flags.empty())
            continue;
        std::string head = text::replace(def.flags, ",", ", ");
        if (!def.value.empty())
            head += " " + def.value;
        const std::string value = default_text(def, defaults);
        out += format(".TP\n.B {}\n{}{}\n", esc(head), esc(def.doc),
                      value.empty() ? "" : esc(" Default: " + value + "."));
    }
    out +=
        format(".TP\n.B {}\n{}\n", esc("-h, --help"), esc("Print the help."));
    return out;
}

std::string flag_for_setting(const std::string& key)
{
    // The option's first spelling: "-o" rather than "--output".
    const std::string long_flag = "--" + text::replace(key, "_", "-");
    for (const OptionDef& def : option_table()) {
        const std::vector<std::string> flags = text::splits(def.flags, ",");
        if (std::find(flags.begin(), flags.end(), long_flag) != flags.end())
            return flags.front();
    }
    return long_flag;
}

} // namespace comicpass
