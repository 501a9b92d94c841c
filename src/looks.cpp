// comicpass: look files (TOML) and the built-in looks.
#include <comicpass/params.h>

#include <fstream>
#include <sstream>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>
#include <toml++/toml.h>

#include <comicpass/error.h>

namespace comicpass {

using OIIO::Strutil::fmt::format;

namespace {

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
color_mode = "static"      # a static outline colour for a grittier style
color = [0.0, 0.0, 0.0]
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

void apply_table(const toml::table& table, const std::string& prefix,
                 const std::string& file, ParamSet& params,
                 std::vector<std::string>* passes)
{
    for (const auto& [k, node] : table) {
        std::string key = prefix.empty() ? std::string(k.str())
                                         : prefix + "." + std::string(k.str());
        std::string where = format("{}:{}", file, node.source().begin.line);
        if (const toml::table* sub = node.as_table()) {
            apply_table(*sub, key, file, params, passes);
            continue;
        }
        if (key == "passes") {
            const toml::array* arr = node.as_array();
            if (!arr || !arr->is_homogeneous(toml::node_type::string))
                fail(ErrorKind::Usage,
                     "{}: 'passes' must be an array of pass names, such as "
                     "[\"flat\", \"outline\"]",
                     where);
            if (passes) {
                passes->clear();
                for (const auto& p : *arr)
                    passes->push_back(std::string(*p.value<std::string>()));
            }
            continue;
        }
        if (auto v = node.value_exact<bool>()) {
            params.set_value(key, *v, where);
        } else if (auto v = node.value_exact<int64_t>()) {
            params.set_value(key, int(*v), where);
        } else if (auto v = node.value_exact<double>()) {
            params.set_value(key, float(*v), where);
        } else if (auto v = node.value_exact<std::string>()) {
            params.set(key, *v, where);
        } else if (const toml::array* arr = node.as_array()) {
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
                params.set_value(key, vec, where);
            else
                params.set_value(key, glm::vec3(vec), where);
        } else {
            fail(ErrorKind::Usage,
                 "{}: '{}' has an unsupported TOML type; expected a bool, "
                 "number, string or array of 3 numbers",
                 where, key);
        }
    }
}

} // namespace

void apply_look_text(const std::string& text, const std::string& file,
                     ParamSet& params, std::vector<std::string>* passes)
{
    toml::table table;
    try {
        table = toml::parse(text, file);
    } catch (const toml::parse_error& e) {
        fail(ErrorKind::Usage, "{}:{}:{}: not a valid TOML look file: {}", file,
             e.source().begin.line, e.source().begin.column, e.description());
    }
    apply_table(table, "", file, params, passes);
}

std::vector<std::string> builtin_look_names()
{
    std::vector<std::string> names;
    for (const BuiltinLook& l : builtin_looks)
        names.push_back(l.name);
    return names;
}

void apply_look(const std::string& name_or_path, ParamSet& params,
                std::vector<std::string>* passes)
{
    if (OIIO::Filesystem::is_regular(name_or_path)) {
        std::ifstream in(name_or_path, std::ios::binary);
        std::stringstream text;
        text << in.rdbuf();
        if (!in)
            fail_setting(ErrorKind::Usage, {"look", name_or_path},
                         "cannot read the file");
        apply_look_text(text.str(), name_or_path, params, passes);
        return;
    }
    for (const BuiltinLook& l : builtin_looks)
        if (name_or_path == l.name) {
            apply_look_text(l.toml, format("look '{}'", l.name), params,
                            passes);
            return;
        }
    fail_setting(ErrorKind::Usage, {"look", name_or_path},
                 "no such file, and not a built-in look; expected a TOML file "
                 "or one of: {}",
                 OIIO::Strutil::join(builtin_look_names(), ", "));
}

} // namespace comicpass
