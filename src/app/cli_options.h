// comicpass: the command line's options, declared once (internal). The one
// table drives the CLI11 parser, --help and the man page, as the
// parameter table does for parameters.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

namespace comicpass {

/// What the command line asked for. Defaults are the library's own
/// (OutputOptions, RenderSettings, GBufferFile), read in cli_options.cpp.
struct Options {
    std::string input;
    std::string output;
    std::string passes;
    std::vector<std::string> sets;
    std::vector<std::string> set_for; ///< SELECTOR, KEY=VALUE, SELECTOR, ...
    std::vector<std::string> looks;
    std::string renderer;
    std::vector<std::string> aovs;
    std::string views;
    int threads = 0;
    std::string data_type;
    std::string compression;
    std::string bits;
    int quality = 0;
    bool keep_layers = false;
    bool masks = false;
    int frame = -1;
    std::string frames;
    bool frames_clamp = false;
    int jobs = 0;
    bool keep_going = false;
    bool skip_existing = false;
    bool no_sync = false;
    bool verbose = false;
    size_t max_pixels = 0;
    std::string strips;
    int strip_rows = 0;
    std::string ocio_config, working_space, param_space, output_space;
    std::string display, view, ocio_look;
    std::vector<std::string> colorspaces;
    bool list_colorspaces = false;
    bool print_ocio_config = false;
    bool print_params_markdown = false;
    bool list_renderers = false;
    bool list_aovs = false;
    bool list_params = false;
    bool json = false;
    bool print_man = false;
    std::string print_completion;
    bool version = false;
    bool quiet = false;

    Options();
};

/// One option: its flags, the name of its value ("" for a flag), its one
/// description, the Options member it sets and the values it accepts.
struct OptionDef {
    using Target =
        std::variant<std::string Options::*,
                     std::vector<std::string> Options::*, int Options::*,
                     size_t Options::*, bool Options::*>;
    std::string flags; ///< "-o,--output"; "" for the positional input
    std::string value; ///< "FILE", or "" for a flag
    std::string doc;
    Target target;
    std::vector<std::string> choices =
        {};               ///< accepted values, when a closed set
    int min = 0, max = 0; ///< accepted range of an int, when max > min
    bool hidden = false;  ///< for tools, not in --help or the man page
    int values = 1;       ///< values per occurrence (a repeatable option)
};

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
