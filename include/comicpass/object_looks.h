// comicpass: per-object looks. Any parameter, or the pass list, can be
// changed for objects, materials or assets chosen by their Cryptomatte
// names — line sets, as Freestyle and Pencil+ have, in a compositing tool.
// Each distinct combination of looks is run as a plan of its own over the
// frame, and laid over the run's look by the Cryptomatte coverage of the
// objects it applies to, so edges stay antialiased.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <comicpass/aov_mapping.h>
#include <comicpass/gbuffer.h>
#include <comicpass/params.h>
#include <comicpass/warnings.h>

namespace comicpass {

class GBufferFile;
class Plan;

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

/// The object looks as they apply to one frame: a plan per combination of
/// looks that some object of the file has, and each pixel's coverage by
/// each combination, from the Cryptomatte ranks.
class ObjectLookMix {
public:
    ObjectLookMix();
    /// Resolve `looks` against the file's Cryptomattes and manifests.
    /// Reports through `warnings` a look whose matte the file lacks and a
    /// selector that matches no name. Throws an input Error for a manifest
    /// that cannot be read.
    ObjectLookMix(const GBufferFile& file, const AovMapping& mapping,
                  const std::vector<ObjectLook>& looks, const ParamSet& params,
                  const std::vector<std::string>& passes,
                  const WarningSink& warnings);
    ObjectLookMix(ObjectLookMix&&) noexcept;
    ObjectLookMix& operator=(ObjectLookMix&&) noexcept;
    ~ObjectLookMix();

    /// No object look applies: the frame is the run's look alone.
    bool empty() const { return m_plans.empty(); }
    size_t size() const { return m_plans.size(); }
    const Plan& plan(size_t variant) const { return *m_plans[variant]; }
    /// "object:ring + material:blue", for -v.
    const std::string& description(size_t variant) const
    {
        return m_descriptions[variant];
    }

    /// Each variant's coverage of rows [y0, y1) of the data window:
    /// `weights[v]` gets width x rows values in [0, 1], and at each pixel
    /// their sum is at most 1 (the rest is the run's look). Reads the
    /// Cryptomatte ranks from the file.
    void coverage(int y0, int y1, std::vector<PixelVector>& weights) const;

private:
    struct Matte; // a Cryptomatte used, and the looks each of its IDs has
    const GBufferFile* m_file = nullptr;
    std::vector<Matte> m_mattes;
    std::vector<std::unique_ptr<Plan>> m_plans;
    std::vector<std::string> m_descriptions;
    std::vector<uint32_t> m_variant_masks; ///< looks of each variant, as bits
};

} // namespace comicpass
