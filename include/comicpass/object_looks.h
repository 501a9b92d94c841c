// comicpass: per-object looks. Any parameter, or the pass list, can be
// changed for objects, materials or assets chosen by their Cryptomatte
// names — line sets, as Freestyle and Pencil+ have, in a compositing tool.
// Each distinct combination of looks is run as a plan of its own over the
// frame, and laid over the run's look by the Cryptomatte coverage of the
// objects it applies to, so edges stay antialiased.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <comicpass/params.h>

namespace comicpass {

/// Which Cryptomatte a selector's names are looked up in.
enum class MatteKind { Object, Material, Asset };

/// "object", "material", "asset".
const char* matte_kind_name(MatteKind kind);

/// Objects, materials or assets by Cryptomatte name: "object:ring",
/// "material:metal*", "asset:/characters/*". The pattern is a shell glob
/// (* ? [...]; * also matches /), matched against the manifest's names;
/// an exact name also matches in a file without a manifest (by its hash).
struct ObjectSelector {
    MatteKind kind = MatteKind::Object;
    std::string pattern;
    std::string text() const; ///< "object:ring"
    bool operator==(const ObjectSelector& o) const
    {
        return kind == o.kind && pattern == o.pattern;
    }
};

/// Parse "object:GLOB", "material:GLOB" or "asset:GLOB". Throws a usage
/// Error naming `source` and the accepted forms.
ObjectSelector parse_object_selector(std::string_view text,
                                     const std::string& source);

/// One parameter a look sets: typed (a look file) or as text (--set-for).
struct ParamAssignment {
    std::string key;
    std::variant<std::string, ParamValue> value;
    std::string source; ///< "look.toml:12", "--set-for object:ring ..."
    void apply(ParamSet& params) const;
};

/// The look of some objects: the run's look with these changes.
struct ObjectLook {
    std::vector<ObjectSelector> selectors; ///< objects matching any
    std::vector<ParamAssignment> assignments;
    std::optional<std::vector<std::string>> passes;
    std::string source; ///< where it was declared
    /// "object:ring, object:pole.*"
    std::string selectors_text() const;
};

/// Add `key=value` (from --set-for) to the look of `selector`: the last
/// look with exactly that one selector, else a new one. "passes=a,b" sets
/// the pass list. Throws a usage Error for a malformed assignment.
void add_object_setting(std::vector<ObjectLook>& looks,
                        const ObjectSelector& selector,
                        std::string_view assignment, const std::string& source);

/// The parameters and passes of a combination of object looks: `params`
/// and `passes` with each chosen look's changes applied in order (later
/// looks win). Throws the usage Error of a bad key or value.
void apply_object_looks(const std::vector<ObjectLook>& looks,
                        const std::vector<size_t>& chosen, ParamSet& params,
                        std::vector<std::string>& passes);

/// Build the plan of every look alone, so a bad key, value or pass name is
/// reported before any file is opened.
void check_object_looks(const std::vector<ObjectLook>& looks,
                        const ParamSet& params,
                        const std::vector<std::string>& passes);

} // namespace comicpass
