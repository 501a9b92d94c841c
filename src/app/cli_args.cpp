// comicpass: the command line read once against the option table before
// CLI11 parses it, so that each usual mistake gets a message of its own
// that names the option and gives the fix, instead of the parser's.
#include "app/cli_args.h"

#include <map>
#include <string>
#include <vector>

#include <comicpass/error.h>
#include <comicpass/params.h>

#include "app/cli_options.h"
#include "util/text.h"

namespace comicpass {

namespace {

std::map<std::string, const OptionDef*> spellings()
{
    std::map<std::string, const OptionDef*> all;
    for (const OptionDef& def : option_table())
        for (const std::string& flag : text::splits(def.flags, ","))
            if (!flag.empty())
                all[flag] = &def;
    return all;
}

bool takes_value(const OptionDef& def) { return !def.value.empty(); }

bool repeatable(const OptionDef& def)
{
    return std::holds_alternative<OptionDef::Field<std::vector<std::string>>>(
        def.target);
}

bool whole_number(const OptionDef& def)
{
    return std::holds_alternative<OptionDef::Field<int>>(def.target) ||
           std::holds_alternative<OptionDef::Field<size_t>>(def.target);
}

// "-o/--output" for messages.
std::string shown(const OptionDef& def)
{
    return text::replace(def.flags, ",", "/");
}

// The options that take KEY=VALUE, and an example of each.
const std::map<std::string, std::string>& assignment_examples()
{
    static const std::map<std::string, std::string> examples = {
        {"--set", "--set outline.radius=3"},
        {"--aov", "--aov albedo=ViewLayer.DiffCol"},
        {"--colorspace", "--colorspace albedo=sRGB"},
    };
    return examples;
}

[[noreturn]] void
unknown_option(const std::string& word,
               const std::map<std::string, const OptionDef*>& all)
{
    std::vector<std::string> names = {"--help"};
    for (const auto& [name, def] : all)
        if (!def->hidden)
            names.push_back(name);
    const std::string flag = word.substr(0, word.find('='));
    const std::string near = closest_match(flag, names);
    fail(ErrorKind::Usage, "{}: not an option{}; see comicpass --help", flag,
         near.empty() ? "" : " (did you mean " + near + "?)");
}

// A number as CLI11 would take it, checked against the option's range.
void check_number(const OptionDef& def, const std::string& flag,
                  const std::string& value)
{
    size_t used = 0;
    long long n = 0;
    try {
        n = std::stoll(value, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    const bool in_range = def.max <= def.min || (n >= def.min && n <= def.max);
    if (used != value.size() || value.empty() || !in_range ||
        (n < 0 && std::holds_alternative<OptionDef::Field<size_t>>(def.target)))
        fail(ErrorKind::Usage, "{} {}: expected a whole number{}", flag, value,
             def.max > def.min ? " from " + std::to_string(def.min) + " to " +
                                     std::to_string(def.max)
                               : std::string(" of 0 or more"));
}

// The words after an option are its values even when they are options
// themselves (`--look --set x=1`): said as the value missing.
void value_not_an_option(const std::map<std::string, const OptionDef*>& all,
                         const std::string& flag, const std::string& value_name,
                         const std::string& word)
{
    const std::string name = word.substr(0, word.find('='));
    if (all.count(name) || name == "-h" || name == "--help")
        fail(ErrorKind::Usage,
             "{}: {} is missing: found the option {} where {} was expected",
             flag, value_name, name, value_name);
}

// An option's value, and the words after it that it takes too (--set-for
// SELECTOR KEY=VALUE), from args[i]; moves `i` past them.
void check_values(const std::vector<std::string>& args, size_t& i,
                  const OptionDef& def, const std::string& flag,
                  const std::string& value,
                  const std::map<std::string, const OptionDef*>& all)
{
    const auto example = assignment_examples().find(def.flags);
    if (example != assignment_examples().end() &&
        value.find('=') == std::string::npos) {
        const bool next_is_value =
            i + 1 < args.size() && !args[i + 1].empty() &&
            args[i + 1][0] != '-' && !text::iends_with(args[i + 1], ".exr");
        fail(ErrorKind::Usage, "{} {}{}: {} takes KEY=VALUE: {}", flag, value,
             next_is_value ? " " + args[i + 1] : "", flag,
             next_is_value ? flag + " " + value + "=" + args[i + 1]
                           : example->second);
    }
    if (whole_number(def))
        check_number(def, flag, value);
    // --set-for SELECTOR KEY=VALUE: the words after the first.
    for (int extra = 1; extra < def.values; ++extra) {
        if (i + 1 >= args.size())
            fail(ErrorKind::Usage, "{} {}: expected {} after it", flag, value,
                 def.value);
        const std::string& more = args[++i];
        value_not_an_option(all, flag, def.value, more);
        if (more.find('=') == std::string::npos)
            fail(ErrorKind::Usage,
                 "{} {} {}: {} takes {}: {} object:ring "
                 "outline.radius=3",
                 flag, value, more, flag, def.value, flag);
    }
}

// What the whole command line holds, for the checks of options together.
struct Seen {
    std::vector<std::string> inputs, listings;
    bool quiet = false, verbose = false, json = false;
};

// Options that contradict each other, or want another with them.
void check_together(const Seen& seen)
{
    if (seen.inputs.size() > 1)
        fail(ErrorKind::Usage,
             "{} and {}: two inputs; comicpass renders one file, or one "
             "sequence given as a pattern (render.####.exr --frames 1-100)",
             seen.inputs[0], seen.inputs[1]);
    if (seen.quiet && seen.verbose)
        fail(ErrorKind::Usage,
             "-q/--quiet and -v/--verbose contradict each other; give one");
    if (seen.listings.size() > 1)
        fail(ErrorKind::Usage, "{} and {}: one listing at a time",
             seen.listings[0], seen.listings[1]);
    if (seen.json && seen.listings.empty())
        fail(ErrorKind::Usage,
             "--json: prints a listing as JSON, and nothing else; expected "
             "--list-params, --list-aovs, --list-renderers or "
             "--list-colorspaces with it");
}

} // namespace

void check_arguments(const std::vector<std::string>& args)
{
    const auto all = spellings();
    std::map<const OptionDef*, std::string> given; // first value of each
    Seen seen;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& word = args[i];
        if (word == "-" || word.empty() || word[0] != '-') {
            seen.inputs.push_back(word);
            continue;
        }
        if (word == "-h" || word == "--help")
            return; // CLI11 prints the help
        if (word == "--")
            break;
        const bool is_long = word.rfind("--", 0) == 0;
        const size_t eq = is_long ? word.find('=') : std::string::npos;
        const std::string flag = word.substr(0, eq);
        auto found = all.find(flag);
        bool attached = false; // -ofile.png, as CLI11 takes it
        if (found == all.end() && !is_long && word.size() > 2 &&
            all.count(word.substr(0, 2))) {
            if (word[2] == '=')
                fail(ErrorKind::Usage,
                     "{}: a short option takes its value after a space: {} "
                     "{}",
                     word, word.substr(0, 2), word.substr(3));
            found = all.find(word.substr(0, 2));
            attached = true;
        }
        if (found == all.end())
            unknown_option(word, all);
        const OptionDef& def = *found->second;
        std::string value;
        if (takes_value(def)) {
            if (eq != std::string::npos)
                value = word.substr(eq + 1);
            else if (attached)
                value = word.substr(2);
            else if (i + 1 < args.size())
                value = args[++i];
            else
                fail(ErrorKind::Usage, "{}: expected {} after it", flag,
                     def.value);
            if (!attached && eq == std::string::npos)
                value_not_an_option(all, flag, def.value, value);
            check_values(args, i, def, flag, value, all);
        }
        if (!repeatable(def)) {
            const auto [it, first] = given.emplace(&def, value);
            if (!first)
                fail(ErrorKind::Usage, "{} is given twice{}; expected it once",
                     shown(def),
                     takes_value(def)
                         ? " (" + it->second + ", then " + value + ")"
                         : std::string());
        }
        seen.quiet = seen.quiet || def.flags == "-q,--quiet";
        seen.json = seen.json || def.flags == "--json";
        seen.verbose = seen.verbose || def.flags == "-v,--verbose";
        if (def.flags.rfind("--list-", 0) == 0)
            seen.listings.push_back(def.flags);
    }
    check_together(seen);
}

} // namespace comicpass
