// comicpass: look files (TOML) and the built-in looks.
#include <comicpass/params.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <toml++/toml.h>

#include <comicpass/error.h>
#include <comicpass/object_looks.h>

#include "params/toml_text.h"
#include "util/files.h"
#include "util/text.h"

namespace comicpass {

using fmt::format;

namespace {

// Look files nest three tables deep at most ([[objects]], a pass, its
// parameter); this is far beyond that and far short of the stack.
constexpr int max_nesting = 64;

struct BuiltinLook {
    const char* name;
    const char* toml;
};

// The built-in looks are ordinary look files, so `--look paper` and a user's
// copy of it behave the same.
const BuiltinLook builtin_looks[] = {
    {"comic", R"(# The improved defaults: every parameter at its default.
)"},
    {"paper",
     R"(# Flores, Alves & Armada, "Comic book shader implementation": the
# paper's settings, weaknesses included.
[flat]
base = "albedo"

[outline]
kernel = "square"          # II.B: a square, not a circle
radius = 1
metric = "distance"        # plain view-space position difference
side = "both"
antialias = false          # "the lack of antialiasing"
depth_adaptive = false     # every fragment treated the same
normal_weight = 0.0        # position edges only
object_weight = 0.0
light_weight = 0.0         # one width everywhere
contour_weight = 0.0       # no inner contours
ink_mode = "static"        # a static outline colour for a grittier style
ink_color = [0.0, 0.0, 0.0]
distortion = 1.5           # Perlin distortion of the lookups...
distortion_space = "screen"  # ...from fragment coordinates
distortion_scale = 24.0

[shade]
space = "uv"               # hatching from the model's texture coordinates
density = 40.0
antialias = false
max_ink = 1.0              # lines grow until the model is black
crosshatch = false
ink_mode = "static"
ink_color = [0.0, 0.0, 0.0]

[dots]
space = "uv"
density = 80.0
mode = "fixed"             # fixed-radius dots, cut off where the light ends
antialias = false
)"},
    {"print",
     R"(# Print: the shaded frame as a four-colour Ben-Day halftone, with ink
# outlines on top, as comics were printed.
passes = ["flat", "shade", "halftone", "outline"]

[halftone]
space = "screen"
pitch = 4.0
screen_angles = [15.0, 75.0, 0.0, 45.0]

[shade]
crosshatch = false
)"},
};

// A parameter's value as the look file gives it: typed, or as text for
// choices (parsed by the parameter's own rules).
std::variant<std::string, ParamValue> node_value(const toml::node& node,
                                                 const std::string& key,
                                                 const std::string& where)
{
    if (auto v = node.value_exact<bool>())
        return ParamValue(*v);
    if (auto v = node.value_exact<int64_t>())
        return ParamValue(int(*v));
    if (auto v = node.value_exact<double>())
        return ParamValue(float(*v));
    if (auto v = node.value_exact<std::string>())
        return *v;
    if (const toml::array* arr = node.as_array()) {
        glm::vec4 vec(0.0f);
        bool ok = arr->size() == 3 || arr->size() == 4;
        for (size_t i = 0; ok && i < arr->size(); ++i) {
            auto x = (*arr)[i].value<double>();
            ok = x.has_value();
            if (ok)
                vec[int(i)] = float(*x);
        }
        if (!ok)
            fail(ErrorKind::Usage,
                 "{}: '{}' is an array; expected 3 or 4 numbers such as "
                 "[0.1, 0.1, 0.1]",
                 where, key);
        if (arr->size() == 4)
            return ParamValue(vec);
        return ParamValue(glm::vec3(vec));
    }
    fail(ErrorKind::Usage,
         "{}: '{}' has an unsupported TOML type; expected a bool, number, "
         "string or array of 3 numbers",
         where, key);
}

std::vector<std::string> pass_list(const toml::node& node,
                                   const std::string& where)
{
    const toml::array* arr = node.as_array();
    if (!arr || !arr->is_homogeneous(toml::node_type::string))
        fail(ErrorKind::Usage,
             "{}: 'passes' must be an array of pass names, such as "
             "[\"flat\", \"outline\"]",
             where);
    std::vector<std::string> names;
    for (const auto& p : *arr)
        names.push_back(std::string(*p.value<std::string>()));
    return names;
}

// What a table's keys set: parameters through `assign`, and the pass list.
// Top-level keys in `skip` are someone else's.
void read_table(const toml::table& table, const std::string& prefix,
                const std::string& file,
                const std::function<void(ParamAssignment)>& assign,
                std::optional<std::vector<std::string>>& passes,
                const std::vector<std::string>& skip = {})
{
    for (const auto& [k, node] : table) {
        if (std::find(skip.begin(), skip.end(), k.str()) != skip.end())
            continue;
        std::string key = prefix.empty() ? std::string(k.str())
                                         : prefix + "." + std::string(k.str());
        std::string where = format("{}:{}", file, node.source().begin.line);
        if (const toml::table* sub = node.as_table()) {
            read_table(*sub, key, file, assign, passes);
            continue;
        }
        if (key == "passes") {
            passes = pass_list(node, where);
            continue;
        }
        assign({key, node_value(node, key, where), where});
    }
}

const char* const object_tables[] = {"objects", "materials", "assets"};

// One [[objects]] (or materials, assets) entry: `match` and what it sets.
ObjectLook read_object_look(const toml::node& node, const char* table_name,
                            const std::string& file)
{
    const std::string where = format("{}:{}", file, node.source().begin.line);
    const toml::table* table = node.as_table();
    if (!table)
        fail(ErrorKind::Usage,
             "{}: '{}' must be an array of tables ([[{}]]), each with "
             "match = \"NAME\" and the parameters it sets",
             where, table_name, table_name);
    // "objects" selects object:NAME, and so on.
    const std::string kind(table_name, std::strlen(table_name) - 1);
    ObjectLook look;
    look.source = where;
    const toml::node* match = table->get("match");
    std::vector<std::string> patterns;
    if (match && match->is_string())
        patterns.push_back(*match->value<std::string>());
    else if (const toml::array* arr = match ? match->as_array() : nullptr;
             arr && arr->is_homogeneous(toml::node_type::string))
        for (const auto& p : *arr)
            patterns.push_back(*p.value<std::string>());
    if (patterns.empty())
        fail(ErrorKind::Usage,
             "{}: a [[{}]] entry needs match = \"NAME\" or a list of names "
             "(Cryptomatte names, glob patterns allowed)",
             where, table_name);
    for (const std::string& p : patterns)
        look.selectors.push_back(parse_object_selector(kind + ":" + p, where));
    read_table(
        *table, "", file,
        [&](ParamAssignment a) { look.assignments.push_back(std::move(a)); },
        look.passes, {"match"});
    return look;
}

} // namespace

void apply_look_text(const std::string& text, const std::string& file,
                     ParamSet& params, std::vector<std::string>* passes,
                     std::vector<ObjectLook>* object_looks)
{
    const TomlNesting n = toml_nesting(text);
    if (n.depth > max_nesting)
        fail(ErrorKind::Usage,
             "{}:{}: tables nested {} deep; a look file may nest them at "
             "most {} deep (outline.radius = 3 is 2 deep)",
             file, n.line, n.depth, max_nesting);
    toml::table table;
    try {
        table = toml::parse(toml_ascii(text, file), file);
    } catch (const toml::parse_error& e) {
        fail(ErrorKind::Usage, "{}:{}:{}: not a valid TOML look file: {}", file,
             e.source().begin.line, e.source().begin.column, e.description());
    }
    for (const char* name : object_tables) {
        const toml::node* node = table.get(name);
        if (!node)
            continue;
        const toml::array* entries = node->as_array();
        if (!entries || !object_looks)
            fail(ErrorKind::Usage,
                 "{}:{}: '{}' must be an array of tables ([[{}]]) in a look "
                 "file given to --look",
                 file, node->source().begin.line, name, name);
        for (const toml::node& entry : *entries)
            object_looks->push_back(read_object_look(entry, name, file));
    }
    std::optional<std::vector<std::string>> pass_names;
    read_table(table, "", file,
               [&](const ParamAssignment& a) { a.apply(params); }, pass_names,
               {std::begin(object_tables), std::end(object_tables)});
    if (pass_names && passes)
        *passes = *pass_names;
}

std::vector<std::string> builtin_look_names()
{
    std::vector<std::string> names;
    for (const BuiltinLook& l : builtin_looks)
        names.push_back(l.name);
    return names;
}

void apply_look(const std::string& name_or_path, ParamSet& params,
                std::vector<std::string>* passes,
                std::vector<ObjectLook>* object_looks)
{
    if (const std::string kind = special_file_kind(name_or_path); !kind.empty())
        fail_setting(ErrorKind::Usage, {"look", name_or_path},
                     "is {}; expected a TOML look file or one of: {}", kind,
                     text::join(builtin_look_names(), ", "));
    std::error_code ec;
    if (std::filesystem::is_regular_file(name_or_path, ec)) {
        std::ifstream in(name_or_path, std::ios::binary);
        std::stringstream text;
        text << in.rdbuf();
        if (!in)
            fail_setting(ErrorKind::Usage, {"look", name_or_path},
                         "cannot read the file");
        apply_look_text(text.str(), name_or_path, params, passes, object_looks);
        return;
    }
    for (const BuiltinLook& l : builtin_looks)
        if (name_or_path == l.name) {
            apply_look_text(l.toml, format("look '{}'", l.name), params, passes,
                            object_looks);
            return;
        }
    fail_setting(ErrorKind::Usage, {"look", name_or_path},
                 "no such file, and not a built-in look; expected a TOML file "
                 "or one of: {}",
                 text::join(builtin_look_names(), ", "));
}

} // namespace comicpass
