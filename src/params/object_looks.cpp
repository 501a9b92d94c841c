// comicpass: per-object looks as declared: selectors, the assignments
// each look makes, and the parameters a combination of looks gives. How
// they are laid over a frame is pipeline/object_look_mix.
#include <comicpass/object_looks.h>

#include <algorithm>

#include <comicpass/error.h>

#include "util/text.h"

namespace comicpass {

namespace {

constexpr MatteKind matte_kinds[] = {MatteKind::Object, MatteKind::Material,
                                     MatteKind::Asset};

} // namespace

const char* matte_kind_name(MatteKind kind)
{
    switch (kind) {
    case MatteKind::Material:
        return "material";
    case MatteKind::Asset:
        return "asset";
    case MatteKind::Object:
        break;
    }
    return "object";
}

std::string ObjectSelector::text() const
{
    return std::string(matte_kind_name(kind)) + ":" + pattern;
}

ObjectSelector parse_object_selector(std::string_view text,
                                     const std::string& source)
{
    const size_t colon = text.find(':');
    const std::string kind(text.substr(0, std::min(colon, text.size())));
    for (MatteKind k : matte_kinds)
        if (colon != std::string_view::npos && colon + 1 < text.size() &&
            text::iequals(kind, matte_kind_name(k)))
            return {k, std::string(text.substr(colon + 1))};
    fail(ErrorKind::Usage,
         "{}: '{}' is not an object selector; expected object:NAME, "
         "material:NAME or asset:NAME, where NAME is a Cryptomatte name or a "
         "glob pattern such as 'pole.*'",
         source, text);
}

void ParamAssignment::apply(ParamSet& params) const
{
    if (const std::string* text = std::get_if<std::string>(&value))
        params.set(key, *text, source);
    else
        params.set_value(key, std::get<ParamValue>(value), source);
}

std::string ObjectLook::selectors_text() const
{
    std::vector<std::string> parts;
    for (const ObjectSelector& s : selectors)
        parts.push_back(s.text());
    return text::join(parts, ", ");
}

void add_object_setting(std::vector<ObjectLook>& looks,
                        const ObjectSelector& selector,
                        std::string_view assignment, const std::string& source)
{
    const size_t eq = assignment.find('=');
    if (eq == std::string_view::npos || eq == 0)
        fail(ErrorKind::Usage, "{}: expected KEY=VALUE after the selector",
             source);
    const std::string key = text::strip(assignment.substr(0, eq));
    const std::string value(assignment.substr(eq + 1));
    ObjectLook* look = nullptr;
    for (auto it = looks.rbegin(); it != looks.rend() && !look; ++it)
        if (it->selectors.size() == 1 && it->selectors[0] == selector)
            look = &*it;
    if (!look) {
        looks.push_back({{selector}, {}, std::nullopt, source});
        look = &looks.back();
    }
    if (key == "passes")
        look->passes = text::splits(value, ",");
    else
        look->assignments.push_back({key, value, source});
}

void apply_object_looks(const std::vector<ObjectLook>& looks,
                        const std::vector<size_t>& chosen, ParamSet& params,
                        std::vector<std::string>& passes)
{
    for (size_t i : chosen) {
        for (const ParamAssignment& a : looks[i].assignments)
            a.apply(params);
        if (looks[i].passes)
            passes = *looks[i].passes;
    }
}

} // namespace comicpass
