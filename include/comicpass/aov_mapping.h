// comicpass: which channels of a file play which role, from a renderer
// preset, auto-detected or forced, and the user's overrides.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <OpenImageIO/paramlist.h>
#include <OpenImageIO/typedesc.h>

#include <comicpass/renderers.h>
#include <comicpass/roles.h>

namespace comicpass {

/// One channel of the input, with the layer/component split renderers use:
/// "ViewLayer.Normal.X" is layer "ViewLayer.Normal", component "X". In a
/// multi-view file the view is not part of the layer: "forward.left.u" is
/// layer "forward", view "left", component "u".
struct ChannelInfo {
    /// Full name, unique in the file: with the part name for a bare channel
    /// of a multi-part file, and with the view in the single-part
    /// multi-view convention ("forward.left.u", "left.R") for a part that
    /// holds one view.
    std::string name;
    std::string layer;     ///< before the view and component; "" for root
    std::string component; ///< after the last '.'
    std::string view;      ///< "" in a file without views, or shared
    int subimage = 0;      ///< EXR part
    int channel = 0;       ///< index within the part
    OIIO::TypeDesc format;
};

/// Distinct layer names in channel order ("" is the root layer).
std::vector<std::string> layer_names(const std::vector<ChannelInfo>& channels);
/// The same, as messages show them: the root layer as "<root>".
std::vector<std::string>
shown_layer_names(const std::vector<ChannelInfo>& channels);

/// Which channels a role was found in.
struct RoleBinding {
    std::string layer;          ///< as found in the file
    std::vector<int> channels;  ///< indices into the file's channel list
    Space space = Space::World; ///< for position and normal
    bool overridden = false;    ///< set by an override rather than the preset
    std::string cryptomatte{};  ///< the Cryptomatte whose rank-0 ID this is
};

/// How the roles of one file map to its channels.
struct AovMapping {
    const RendererPreset* preset = nullptr;
    bool auto_detected = true;
    /// Why this preset: "from the header: attribute 'arnold/AA_samples'",
    /// "from layer names: ...", or "forced by --renderer".
    std::string detection;
    std::string view; ///< the view mapped, in a multi-view file
    std::vector<std::optional<RoleBinding>> roles; ///< indexed by Role
    /// Why a role is unbound when a layer of the right name was found but
    /// unusable ("layer 'Normal' has 2 channels (X, Y); expected 3").
    std::vector<std::string> problems; ///< indexed by Role
    /// What the mapping had to leave aside, to be reported as warnings
    /// ("Cryptomatte 'X' is 16-bit: ...").
    std::vector<std::string> warnings;

    const std::optional<RoleBinding>& operator[](Role role) const
    {
        return roles[static_cast<int>(role)];
    }
    bool has(Role role) const { return (*this)[role].has_value(); }
};

/// Options that steer AOV mapping.
struct MappingOptions {
    std::string renderer; ///< forced preset name, or "" to auto-detect
    std::vector<std::pair<Role, std::string>> overrides; ///< role = layer
    /// In a multi-view file, the view to map ("" is the default view, the
    /// first of the file's views).
    std::string view;
};

/// Pick a renderer preset (forced or auto-detected) and bind every role it
/// can find among `channels` of the file `file_name`, then apply the
/// overrides. Missing roles are left unbound, not an error: the plan
/// decides what it needs.
/// Auto-detection reads the header first (attributes and Software words
/// only one renderer writes), then the layer names: the preset with the
/// most roles in layers of its own names wins, ties going to the one
/// binding more roles in all, then to the earlier preset. A file whose
/// layers say nothing particular (root R, G, B, A, Z) gets "generic".
AovMapping map_aovs(const std::string& file_name,
                    const std::vector<ChannelInfo>& channels,
                    const OIIO::ParamValueList& metadata,
                    const MappingOptions& options);

/// A role the plan needs and the passes that need it.
struct MissingRole {
    Role role;
    std::string needed_by; ///< "shade, dots"
};

/// Throw one Error listing every role of `missing`: the channel names the
/// preset tried, what was found instead, how to enable the AOV in that
/// renderer, and the layers the file has. Does nothing when it is empty.
void check_missing_roles(const std::string& file_name,
                         const std::vector<ChannelInfo>& channels,
                         const AovMapping& mapping,
                         const std::vector<MissingRole>& missing);

} // namespace comicpass
