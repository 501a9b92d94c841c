// comicpass: the one parameter table. Every pass parameter is declared once,
// with its type, default, range and doc; --set, --list-params, --help, look
// files and the man page all read the same declarations.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace comicpass {

enum class ParamType { Bool, Int, Float, Choice, Color, Vector, Vector4, Path };

/// A parameter value. Choice parameters hold the index of the choice; paths
/// hold the file name as given ("" for none).
using ParamValue =
    std::variant<bool, int, float, glm::vec3, glm::vec4, std::string>;

/// The declaration of one parameter.
struct ParamDef {
    std::string key; ///< "outline.radius"
    ParamType type = ParamType::Float;
    ParamValue default_value;
    double min = 0.0, max = 0.0;      ///< inclusive range (Int, Float)
    std::vector<std::string> choices; ///< for Choice
    std::string doc;                  ///< one line
    std::string former_key; ///< its key before a rename, still accepted
    /// A length in pixels of a frame size.reference_height lines high: it
    /// scales with the frame's height unless size.mode=pixels.
    bool pixel_size = false;
    /// A pixel size's smallest drawable size: a smaller frame never draws
    /// it below this many pixels (a line of a pixel, a dot or hatch period
    /// a mark and a gap fit in), unless the value given is smaller still.
    float smallest_drawn = 0.0f;

    /// A pixel size as a frame drawn at `scale` of the reference draws it.
    float drawn_size(float value, float scale) const;

    /// The doc, with the former key when there is one.
    std::string doc_text() const;

    const char* type_name() const;
    /// "0 .. 32", "square | circle", "RGB (sRGB display)", ...
    std::string range_text() const;
    /// The value as a user would type it: "2", "circle", "0,0,0".
    std::string format(const ParamValue& value) const;
    /// Parse `text` and range-check it. `source` ("--set", "look.toml:12")
    /// goes into the Error thrown on a bad value.
    ParamValue parse(std::string_view text, const std::string& source) const;
    /// Range-check a typed value (from a look file).
    ParamValue check(const ParamValue& value, const std::string& source) const;
};

/// Values for every declared parameter, each starting at its default.
class ParamSet {
public:
    explicit ParamSet(const std::vector<ParamDef>& defs);

    /// Set from text (`--set key=value`). Throws a usage Error naming the
    /// key, the source, the valid range and the closest valid key.
    void set(const std::string& key, std::string_view text,
             const std::string& source);
    /// Set a typed value (look files), with the same checks.
    void set_value(const std::string& key, const ParamValue& value,
                   const std::string& source);

    const ParamValue& get(const std::string& key) const;
    const ParamDef& def(const std::string& key) const;
    /// Where the current value came from: "default", "--set", "look.toml:3".
    const std::string& source(const std::string& key) const;
    const std::vector<ParamDef>& defs() const { return m_defs; }
    /// Each setting made under a parameter's former key, for a warning:
    /// "--set shade.light=phong: shade.light is now light.source".
    const std::vector<std::string>& renamed_keys_used() const
    {
        return m_renamed;
    }

    /// Resolve the values for a frame `height` lines high (its display
    /// window): pixel-size parameters are then scaled by pixel_scale().
    /// 0 (the default) resolves them as given.
    void set_frame_height(int height) { m_frame_height = height; }
    /// What pixel-size parameters are multiplied by: the frame height over
    /// size.reference_height with size.mode=reference, else 1.
    float pixel_scale() const;

    /// A pixel size of the frame resolved for: the value given, and the
    /// size it is drawn at (scaled, then held at its smallest drawable).
    struct DrawnSize {
        std::string key;
        float given, drawn;
        bool held; ///< drawn at its smallest drawable size, not scaled
    };
    std::vector<DrawnSize> drawn_sizes() const;
    /// One line on the scale the frame is drawn at, for -v and
    /// --list-aovs: "drawn at 0.167 of the 1080-line size (180 lines);
    /// held at their smallest drawable sizes: outline.radius 1 px (0.33
    /// scaled), ...", naming the sizes of the passes `passes` only.
    std::string drawn_scale_text(const std::vector<std::string>& passes) const;

    /// Whether `other`, a set of the same parameters, resolves every value
    /// as this one does (wherever the values came from).
    bool same_values(const ParamSet& other) const
    {
        return m_values == other.m_values &&
               m_frame_height == other.m_frame_height;
    }

private:
    size_t index_of(const std::string& key, const std::string& source) const;
    void note_renamed(const std::string& key, size_t index,
                      const std::string& source);

    std::vector<ParamDef> m_defs;
    std::map<std::string, size_t> m_index;
    std::vector<ParamValue> m_values;
    std::vector<std::string> m_sources;
    std::vector<std::string> m_renamed;
    int m_frame_height = 0;
};

/// The closest key of `candidates` to `key` by edit distance, for "did you
/// mean" hints; "" if nothing is reasonably close.
std::string closest_match(const std::string& key,
                          const std::vector<std::string>& candidates);

/// A pass's parameter declarations, bound to the members of its parameter
/// struct `P`. Declaring a parameter here is the only place its default,
/// range and doc are written.
template <class P> class ParamTable {
public:
    explicit ParamTable(std::string pass) : m_pass(std::move(pass)) {}

    ParamTable& real(float P::*member, const char* name, float def, float min,
                     float max, std::string doc)
    {
        return add(member,
                   {key(name), ParamType::Float, def, min, max, {}, doc, {}});
    }
    ParamTable& integer(int P::*member, const char* name, int def, int min,
                        int max, const char* doc)
    {
        return add(member, {key(name),
                            ParamType::Int,
                            def,
                            double(min),
                            double(max),
                            {},
                            doc,
                            {}});
    }
    ParamTable& flag(bool P::*member, const char* name, bool def,
                     const char* doc)
    {
        return add(member,
                   {key(name), ParamType::Bool, def, 0, 1, {}, doc, {}});
    }
    /// A colour, given by users in sRGB display-referred terms.
    ParamTable& color(glm::vec3 P::*member, const char* name, glm::vec3 def,
                      const char* doc)
    {
        return add(member,
                   {key(name), ParamType::Color, def, 0, 1, {}, doc, {}});
    }
    /// A direction or other free 3-vector.
    ParamTable& vector(glm::vec3 P::*member, const char* name, glm::vec3 def,
                       const char* doc)
    {
        return add(member,
                   {key(name), ParamType::Vector, def, 0, 0, {}, doc, {}});
    }
    /// Four numbers, each within [min, max] (screen angles, ...).
    ParamTable& vector4(glm::vec4 P::*member, const char* name, glm::vec4 def,
                        float min, float max, const char* doc)
    {
        return add(member,
                   {key(name), ParamType::Vector4, def, min, max, {}, doc, {}});
    }
    /// A file to read, "" for none (the parameter's built-in data).
    ParamTable& path(std::string P::*member, const char* name, const char* doc)
    {
        return add(
            member,
            {key(name), ParamType::Path, std::string(), 0, 0, {}, doc, {}});
    }
    /// An enumeration; `choices` are the names of E's values 0, 1, 2 ...
    template <class E>
    ParamTable& choice(E P::*member, const char* name, E def,
                       std::vector<std::string> choices, std::string doc)
    {
        m_defs.push_back({key(name),
                          ParamType::Choice,
                          int(def),
                          0,
                          double(choices.size() - 1),
                          std::move(choices),
                          doc,
                          {}});
        m_stores.push_back([member](P& p, const ParamValue& v) {
            p.*member = E(std::get<int>(v));
        });
        return *this;
    }

    /// The last parameter declared is a length in pixels at the reference
    /// resolution (see ParamSet::pixel_scale), never drawn smaller than
    /// `smallest_drawn` pixels on a smaller frame (unless given smaller).
    ParamTable& pixel_size(float smallest_drawn = 0.0f)
    {
        m_defs.back().pixel_size = true;
        m_defs.back().smallest_drawn = smallest_drawn;
        return *this;
    }

    /// Declarations several tables share, made by `declare(table)` (the
    /// pattern passes' layout, passes/common/pattern.h).
    template <class F> ParamTable& with(F&& declare)
    {
        declare(*this);
        return *this;
    }

    /// The last parameter declared was called `key` before: look files and
    /// scripts that use it keep working.
    ParamTable& formerly(const char* key)
    {
        m_defs.back().former_key = key;
        return *this;
    }

    const std::vector<ParamDef>& defs() const { return m_defs; }

    /// The parameter struct filled from `set`, pixel sizes scaled to the
    /// frame `set` is resolved for.
    P resolve(const ParamSet& set) const
    {
        P params{};
        const float scale = set.pixel_scale();
        for (size_t i = 0; i < m_defs.size(); ++i) {
            const ParamValue& value = set.get(m_defs[i].key);
            if (m_defs[i].pixel_size && scale != 1.0f)
                m_stores[i](params, m_defs[i].drawn_size(std::get<float>(value),
                                                         scale));
            else
                m_stores[i](params, value);
        }
        return params;
    }

    /// The struct at default values (for tests and benchmarks).
    P defaults() const
    {
        P params{};
        for (size_t i = 0; i < m_defs.size(); ++i)
            m_stores[i](params, m_defs[i].default_value);
        return params;
    }

private:
    std::string key(const char* name) const { return m_pass + "." + name; }

    template <class T> ParamTable& add(T P::*member, ParamDef def)
    {
        m_defs.push_back(std::move(def));
        m_stores.push_back([member](P& p, const ParamValue& v) {
            p.*member = std::get<T>(v);
        });
        return *this;
    }

    std::string m_pass;
    std::vector<ParamDef> m_defs;
    std::vector<std::function<void(P&, const ParamValue&)>> m_stores;
};

/// How pixel sizes (outline widths, pattern pitches, ...) relate to the
/// frame: the "size" group, read by ParamSet::pixel_scale.
enum class PixelSizes { Reference, Pixels };
struct SizeParams {
    PixelSizes mode;
    int reference_height;
};
const ParamTable<SizeParams>& size_table();

struct ObjectLook;

/// Apply a look: a built-in name ("paper", "comic", "print") or a TOML
/// file whose keys are parameter keys (`[outline] radius = 2`, or dotted
/// `outline.radius = 2`). A top-level `passes = ["flat", "outline"]` sets
/// the pass list when `passes` is non-null. Arrays of tables `[[objects]]`,
/// `[[materials]]` and `[[assets]]`, each with `match = "NAME"` (or a list
/// of names; glob patterns allowed) and the parameters (and `passes`) it
/// changes, are per-object looks (see object_looks.h), added to
/// `object_looks`; without it they are an error. Errors carry `file:line`.
void apply_look(const std::string& name_or_path, ParamSet& params,
                std::vector<std::string>* passes,
                std::vector<ObjectLook>* object_looks = nullptr);

/// apply_look() of a look file's text; `file` names it in messages.
void apply_look_text(const std::string& text, const std::string& file,
                     ParamSet& params, std::vector<std::string>* passes,
                     std::vector<ObjectLook>* object_looks = nullptr);

/// Names of the built-in looks.
std::vector<std::string> builtin_look_names();

/// The declarations of every parameter of every pass, in registry order:
/// ParamSet(all_param_defs()) is a run's parameters at their defaults.
const std::vector<ParamDef>& all_param_defs();

} // namespace comicpass
