// comicpass: renderer presets, mapping semantic roles to AOV names.
#pragma once

#include <string>
#include <vector>

#include <comicpass/roles.h>

namespace comicpass {

/// The coordinate space a renderer writes position and normal in.
enum class Space { World, Camera };

const char* space_name(Space space);

/// One way a role may appear in a file: a layer name and, optionally, the
/// exact components to take from it. With no components, the layer's own
/// channels are used in their canonical order (R,G,B / X,Y,Z / U,V).
struct AovCandidate {
    std::string layer;                   ///< "Normal", "N", "" (root layer)
    std::vector<std::string> components; ///< {"A"} for alpha in "Combined"
    Space space = Space::World;          ///< for position and normal candidates
};

/// Where a role comes from in one renderer's files.
struct RoleSource {
    Role role;
    std::vector<AovCandidate> candidates; ///< tried in order
    std::string enable_hint; ///< how to turn the pass on in the renderer
};

/// A renderer's naming convention for AOVs.
struct RendererPreset {
    std::string name;        ///< "blender", "arnold", ...
    std::string description; ///< one line, with the versions covered
    std::vector<RoleSource> roles;
    /// Header attributes only this renderer writes: names, or prefixes
    /// ending in '/' ("arnold/"), compared ignoring case.
    std::vector<std::string> header_marks;
    /// Words of the `Software` attribute that name it ("Blender").
    std::vector<std::string> software_marks;
    /// Its object and material index passes hold whole numbers (Unreal's
    /// Object Ids are colours, not indices).
    bool integer_ids = true;

    const RoleSource* source(Role role) const;
};

/// Every preset, in auto-detection priority order ("generic" last).
const std::vector<RendererPreset>& renderer_presets();

/// The preset named `name`, or nullptr.
const RendererPreset* find_renderer_preset(const std::string& name);

} // namespace comicpass
