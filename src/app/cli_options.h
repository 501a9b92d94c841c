// comicpass: the command line's options, declared once (internal). The one
// table drives the CLI11 parser, the checks before it, --help, the man page
// and the shell completion, as the parameter table does for parameters;
// each row sets its field directly, so nothing is parsed twice.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include <comicpass/color.h>
#include <comicpass/options.h>
#include <comicpass/render.h>

namespace comicpass {

/// What the command line asked for. The settings the library has a struct
/// for are held in that struct, so their defaults are the library's own;
/// the rest are the command line's. Each member is set by one row of
/// option_table(), or is filled in from those rows (render.plan and the
/// like, by cli.cpp).
struct Options {
    RenderSettings render; ///< mapping.renderer, output, max_pixels, strips
    ColorOptions color;    ///< every OCIO name but the --colorspace pairs
    BatchOptions batch;    ///< keep_going, skip_existing
    std::string input;
    std::string output; ///< a file, "-", or a sequence pattern
    std::string passes;
    std::vector<std::string> sets;
    std::vector<std::string> set_for; ///< SELECTOR, KEY=VALUE, SELECTOR, ...
    std::vector<std::string> looks;
    std::vector<std::string> aovs;        ///< ROLE=LAYER
    std::vector<std::string> colorspaces; ///< ROLE=NAME
    std::string views;
    int threads = 0; ///< per frame; 0 is every core
    int jobs = 0;    ///< frames at once; 0 is one per core for sequences
    int frame = -1;  ///< -1: the trailing digits of the input's name
    std::string frames;
    bool frames_clamp = false;
    bool verbose = false;
    bool quiet = false;
    bool list_colorspaces = false;
    bool list_renderers = false;
    bool list_aovs = false;
    bool list_params = false;
    bool json = false;
    bool print_ocio_config = false;
    bool print_params_markdown = false;
    bool print_man = false;
    std::string print_completion;
    bool version = false;
};

/// One option: its flags, the name of its value ("" for a flag), its one
/// description, the field of Options it sets and the values it accepts.
struct OptionDef {
    /// The field an option sets, reached from the Options being parsed.
    template <class T> using Field = T& (*)(Options&);
    using Target =
        std::variant<Field<std::string>, Field<std::vector<std::string>>,
                     Field<int>, Field<size_t>, Field<bool>, Field<SampleType>,
                     Field<StripMode>>;
    std::string flags; ///< "-o,--output"; "" for the positional input
    std::string value; ///< "FILE", or "" for a flag
    std::string doc;
    Target target;
    /// Accepted values, when a closed set; an enum field's are the names
    /// of its values.
    std::vector<std::string> choices = {};
    int min = 0, max = 0; ///< accepted range of an int, when max > min
    bool hidden = false;  ///< for tools, not in --help or the man page
    int values = 1;       ///< values per occurrence (a repeatable option)
    bool clears = false;  ///< a flag that sets its field false (--no-sync)
};

/// The field at the end of a path of members from Options, as an
/// OptionDef::Field: field<&Options::render, &RenderSettings::strips>.
template <auto... Path> auto& field(Options& options)
{
    return (options.*....*Path);
}

/// Every option, in the order --help and the man page list them.
const std::vector<OptionDef>& option_table();

/// Declare every option of the table to `app`, bound to `options`.
void add_options(CLI::App& app, Options& options);

/// --help, from the same table, in 80 columns; `passes` lists the passes.
/// The parameters are left to --list-params and the man page.
std::string help_text(const std::string& passes);

/// The man page's OPTIONS entries, from the same table.
std::string man_options();

/// The flag that carries a library Setting key ("passes" is "--passes",
/// "output" is "-o").
std::string flag_for_setting(const std::string& key);

} // namespace comicpass
