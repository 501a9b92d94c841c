// comicpass: parameter parsing, checking and lookup.
#include <comicpass/params.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include <comicpass/error.h>

#include "util/text.h"

namespace comicpass {

using fmt::format;

const char* ParamDef::type_name() const
{
    switch (type) {
    case ParamType::Bool:
        return "bool";
    case ParamType::Int:
        return "int";
    case ParamType::Float:
        return "float";
    case ParamType::Choice:
        return "choice";
    case ParamType::Color:
        return "color";
    case ParamType::Vector:
        return "vector";
    case ParamType::Vector4:
        return "vector4";
    case ParamType::Path:
        return "path";
    }
    return "?";
}

namespace {

std::string format_number(double v)
{
    std::string s = format("{:g}", v);
    return s;
}

} // namespace

std::string ParamDef::range_text() const
{
    switch (type) {
    case ParamType::Bool:
        return "true | false";
    case ParamType::Int:
    case ParamType::Float:
        return format_number(min) + " .. " + format_number(max) +
               (pixel_size ? " px" : "");
    case ParamType::Choice:
        return text::join(choices, " | ");
    case ParamType::Color:
        return "R,G,B in 0 .. 1 (sRGB display), or #rrggbb";
    case ParamType::Vector:
        return "X,Y,Z";
    case ParamType::Vector4:
        return "A,B,C,D each in " + format_number(min) + " .. " +
               format_number(max);
    case ParamType::Path:
        return "a file, or empty for the built-in";
    }
    return "";
}

std::string ParamDef::format(const ParamValue& value) const
{
    switch (type) {
    case ParamType::Bool:
        return std::get<bool>(value) ? "true" : "false";
    case ParamType::Int:
        return std::to_string(std::get<int>(value));
    case ParamType::Float:
        return format_number(std::get<float>(value));
    case ParamType::Choice:
        return choices[size_t(std::get<int>(value))];
    case ParamType::Color:
    case ParamType::Vector: {
        const glm::vec3& v = std::get<glm::vec3>(value);
        return format_number(v.x) + "," + format_number(v.y) + "," +
               format_number(v.z);
    }
    case ParamType::Vector4: {
        const glm::vec4& v = std::get<glm::vec4>(value);
        return format_number(v.x) + "," + format_number(v.y) + "," +
               format_number(v.z) + "," + format_number(v.w);
    }
    case ParamType::Path:
        return std::get<std::string>(value);
    }
    return "";
}

namespace {

[[noreturn]] void bad_value(const ParamDef& def, std::string_view text,
                            const std::string& source, const char* why)
{
    fail(ErrorKind::Usage,
         "{}: bad value '{}' for {} ({}): {}; expected {} ({})", source, text,
         def.key, def.type_name(), why, def.range_text(), def.doc);
}

bool parse_float(std::string_view text, float& out)
{
    const std::string t = text::strip(text);
    if (t.empty())
        return false;
    std::string s(t);
    char* end = nullptr;
    out = std::strtof(s.c_str(), &end);
    return end && *end == 0 && std::isfinite(out);
}

bool parse_vec3(std::string_view text, glm::vec3& out, bool allow_hex)
{
    const std::string t = text::strip(text);
    if (allow_hex && t.size() == 7 && t[0] == '#') {
        unsigned v = 0;
        for (char c : t.substr(1)) {
            int d = std::isdigit((unsigned char)c) ? c - '0'
                    : (c >= 'a' && c <= 'f')       ? c - 'a' + 10
                    : (c >= 'A' && c <= 'F')       ? c - 'A' + 10
                                                   : -1;
            if (d < 0)
                return false;
            v = v * 16 + unsigned(d);
        }
        out = glm::vec3((v >> 16) & 255, (v >> 8) & 255, v & 255) / 255.0f;
        return true;
    }
    std::vector<std::string> parts = text::splits(std::string(t), ",");
    if (parts.size() == 1 && allow_hex) { // a grey level
        float g;
        if (!parse_float(parts[0], g))
            return false;
        out = glm::vec3(g);
        return true;
    }
    if (parts.size() != 3)
        return false;
    for (int i = 0; i < 3; ++i)
        if (!parse_float(parts[size_t(i)], out[i]))
            return false;
    return true;
}

} // namespace

ParamValue ParamDef::parse(std::string_view text,
                           const std::string& source) const
{
    switch (type) {
    case ParamType::Bool: {
        std::string t = text::lower(text::strip(text));
        if (t == "true" || t == "1" || t == "on" || t == "yes")
            return true;
        if (t == "false" || t == "0" || t == "off" || t == "no")
            return false;
        bad_value(*this, text, source, "not a boolean");
    }
    case ParamType::Int: {
        std::string t(text::strip(text));
        char* end = nullptr;
        long v = t.empty() ? 0 : std::strtol(t.c_str(), &end, 10);
        if (t.empty() || *end != 0)
            bad_value(*this, text, source, "not an integer");
        if (v < long(min) || v > long(max))
            bad_value(*this, text, source, "out of range");
        return int(v);
    }
    case ParamType::Float: {
        float v;
        if (!parse_float(text, v)) {
            // A number, but past a float's range (1e400, inf).
            const std::string t = text::strip(text);
            char* end = nullptr;
            std::strtod(t.c_str(), &end);
            const bool number =
                !t.empty() && end && *end == 0 && !text::icontains(t, "nan");
            bad_value(*this, text, source,
                      number ? "out of range" : "not a number");
        }
        return check(v, source);
    }
    case ParamType::Choice: {
        std::string t(text::strip(text));
        for (size_t i = 0; i < choices.size(); ++i)
            if (text::iequals(t, choices[i]))
                return int(i);
        const std::string near = closest_match(text::lower(t), choices);
        const std::string why =
            near.empty()
                ? "not one of the choices"
                : "not one of the choices (did you mean '" + near + "'?)";
        bad_value(*this, text, source, why.c_str());
    }
    case ParamType::Color:
    case ParamType::Vector: {
        glm::vec3 v;
        if (!parse_vec3(text, v, type == ParamType::Color))
            bad_value(*this, text, source, "not three comma-separated numbers");
        return check(v, source);
    }
    case ParamType::Vector4: {
        std::vector<std::string> parts = text::splits(std::string(text), ",");
        glm::vec4 v;
        bool ok = parts.size() == 4;
        for (int i = 0; ok && i < 4; ++i)
            ok = parse_float(parts[size_t(i)], v[i]);
        if (!ok)
            bad_value(*this, text, source, "not four comma-separated numbers");
        return check(v, source);
    }
    case ParamType::Path:
        return std::string(text::strip(text));
    }
    bad_value(*this, text, source, "unknown type");
}

ParamValue ParamDef::check(const ParamValue& value,
                           const std::string& source) const
{
    auto reject = [&](const char* why) {
        bad_value(*this,
                  std::visit(
                      [&](auto&& v) -> std::string {
                          using T = std::decay_t<decltype(v)>;
                          if constexpr (std::is_same_v<T, glm::vec3>)
                              return fmt::format("{},{},{}", v.x, v.y, v.z);
                          else if constexpr (std::is_same_v<T, glm::vec4>)
                              return fmt::format("{},{},{},{}", v.x, v.y, v.z,
                                                 v.w);
                          else
                              return fmt::format("{}", v);
                      },
                      value),
                  source, why);
    };
    switch (type) {
    case ParamType::Bool:
        if (!std::holds_alternative<bool>(value))
            reject("not a boolean");
        return value;
    case ParamType::Int:
    case ParamType::Choice: {
        if (!std::holds_alternative<int>(value))
            reject(type == ParamType::Int ? "not an integer" : "not a choice");
        int v = std::get<int>(value);
        if (v < int(min) || v > int(max))
            reject("out of range");
        return value;
    }
    case ParamType::Float: {
        float v = 0.0f;
        if (std::holds_alternative<float>(value))
            v = std::get<float>(value);
        else if (std::holds_alternative<int>(value))
            v = float(std::get<int>(value));
        else
            reject("not a number");
        if (!std::isfinite(v) || v < float(min) || v > float(max))
            reject("out of range");
        return v;
    }
    case ParamType::Color:
    case ParamType::Vector: {
        if (!std::holds_alternative<glm::vec3>(value))
            reject("not three numbers");
        glm::vec3 v = std::get<glm::vec3>(value);
        for (int i = 0; i < 3; ++i)
            if (!std::isfinite(v[i]) ||
                (type == ParamType::Color && (v[i] < 0.0f || v[i] > 1.0f)))
                reject("out of range");
        if (type == ParamType::Vector && v == glm::vec3(0.0f))
            reject("a zero vector has no direction");
        return value;
    }
    case ParamType::Vector4: {
        if (!std::holds_alternative<glm::vec4>(value))
            reject("not four numbers");
        glm::vec4 v = std::get<glm::vec4>(value);
        for (int i = 0; i < 4; ++i)
            if (!std::isfinite(v[i]) || v[i] < float(min) || v[i] > float(max))
                reject("out of range");
        return value;
    }
    case ParamType::Path:
        if (!std::holds_alternative<std::string>(value))
            reject("not a file name");
        return value;
    }
    return value;
}

ParamSet::ParamSet(const std::vector<ParamDef>& defs)
    : m_defs(defs), m_values(defs.size()), m_sources(defs.size(), "default")
{
    for (size_t i = 0; i < m_defs.size(); ++i) {
        m_index[m_defs[i].key] = i;
        if (!m_defs[i].former_key.empty())
            m_index[m_defs[i].former_key] = i;
        m_values[i] = m_defs[i].default_value;
    }
}

float ParamSet::pixel_scale() const
{
    const auto mode = m_index.find("size.mode");
    if (m_frame_height <= 0 || mode == m_index.end() ||
        PixelSizes(std::get<int>(m_values[mode->second])) !=
            PixelSizes::Reference)
        return 1.0f;
    const int reference =
        std::get<int>(m_values[m_index.at("size.reference_height")]);
    return float(m_frame_height) / float(reference);
}

const ParamTable<SizeParams>& size_table()
{
    using P = SizeParams;
    static const ParamTable<P> table =
        ParamTable<P>("size")
            .choice(&P::mode, "mode", PixelSizes::Reference,
                    {"reference", "pixels"},
                    "pixel sizes (widths, pitches, reaches) are for a frame "
                    "size.reference_height lines high and scale with the "
                    "frame's height, so a proxy looks like the final frame "
                    "downscaled, but never below what a smaller frame can "
                    "draw (lines of a pixel, hatching and dots of 3 px); or "
                    "they are pixels at any resolution")
            .integer(&P::reference_height, "reference_height", 1080, 1, 65536,
                     "frame height (display window lines) at which pixel "
                     "sizes are as given");
    return table;
}

std::string ParamDef::doc_text() const
{
    std::string text = doc;
    if (smallest_drawn > 0)
        text +=
            comicpass::format("; a smaller frame draws it at {} px at least",
                              format_number(smallest_drawn));
    return former_key.empty() ? text : text + " (formerly " + former_key + ")";
}

float ParamDef::drawn_size(float value, float scale) const
{
    // Held where scaling would make it too small to draw, but never made
    // larger than the value given.
    return std::max(value * scale, std::min(value, smallest_drawn));
}

std::vector<ParamSet::DrawnSize> ParamSet::drawn_sizes() const
{
    const float scale = pixel_scale();
    std::vector<DrawnSize> sizes;
    for (size_t i = 0; i < m_defs.size(); ++i) {
        if (!m_defs[i].pixel_size)
            continue;
        const float given = std::get<float>(m_values[i]);
        const float drawn = m_defs[i].drawn_size(given, scale);
        sizes.push_back({m_defs[i].key, given, drawn, drawn != given * scale});
    }
    return sizes;
}

std::string
ParamSet::drawn_scale_text(const std::vector<std::string>& passes) const
{
    const float scale = pixel_scale();
    if (scale == 1.0f) {
        if (m_frame_height > 0 &&
            PixelSizes(std::get<int>(get("size.mode"))) == PixelSizes::Pixels)
            return "pixel sizes as given (size.mode=pixels)";
        return format("pixel sizes as given ({}-line frame, the reference)",
                      m_frame_height);
    }
    std::string text =
        format("pixel sizes drawn at {} of their {}-line size ({}-line frame)",
               format_number(std::round(scale * 1000.0) / 1000.0),
               std::get<int>(get("size.reference_height")), m_frame_height);
    std::vector<std::string> held;
    for (const DrawnSize& s : drawn_sizes())
        if (s.held &&
            std::find(passes.begin(), passes.end(),
                      s.key.substr(0, s.key.find('.'))) != passes.end())
            held.push_back(format(
                "{} {} px ({} scaled)", s.key, format_number(s.drawn),
                format_number(std::round(s.given * scale * 100.0) / 100.0)));
    if (!held.empty())
        text += "; held at their smallest drawable sizes: " +
                text::join(held, ", ");
    return text;
}

size_t ParamSet::index_of(const std::string& key,
                          const std::string& source) const
{
    auto it = m_index.find(key);
    if (it != m_index.end())
        return it->second;
    std::vector<std::string> keys, same_name;
    for (const ParamDef& d : m_defs) {
        keys.push_back(d.key);
        // "radius" for outline.radius: the pass left out.
        if (d.key.size() > key.size() + 1 &&
            d.key.compare(d.key.size() - key.size() - 1, std::string::npos,
                          "." + key) == 0)
            same_name.push_back(d.key);
    }
    std::string near = same_name.empty() ? closest_match(key, keys)
                                         : text::join(same_name, "' or '");
    fail(ErrorKind::Usage, "{}: '{}' is not a parameter{}{}", source, key,
         near.empty() ? "" : " (did you mean '" + near + "'?)",
         "; see comicpass --list-params");
}

void ParamSet::note_renamed(const std::string& key, size_t i,
                            const std::string& source)
{
    if (key != m_defs[i].key)
        m_renamed.push_back(format("{}: {} is now {} (the former key is "
                                   "still accepted)",
                                   source, key, m_defs[i].key));
}

void ParamSet::set(const std::string& key, std::string_view text,
                   const std::string& source)
{
    size_t i = index_of(key, source);
    note_renamed(key, i, source);
    m_values[i] = m_defs[i].parse(text, source);
    m_sources[i] = source;
}

void ParamSet::set_value(const std::string& key, const ParamValue& value,
                         const std::string& source)
{
    size_t i = index_of(key, source);
    note_renamed(key, i, source);
    m_values[i] = m_defs[i].check(value, source);
    m_sources[i] = source;
}

const ParamValue& ParamSet::get(const std::string& key) const
{
    return m_values[index_of(key, "internal")];
}

const ParamDef& ParamSet::def(const std::string& key) const
{
    return m_defs[index_of(key, "internal")];
}

const std::string& ParamSet::source(const std::string& key) const
{
    return m_sources[index_of(key, "internal")];
}

std::string closest_match(const std::string& key,
                          const std::vector<std::string>& candidates)
{
    return text::closest(key, candidates);
}

} // namespace comicpass
