// comicpass: which channels of a file play which role, from a renderer
// preset, auto-detected or forced, and the user's overrides.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "exr/part_header.h"

#include <comicpass/options.h>
#include <comicpass/roles.h>

#include "gbuffer/channels.h"
#include "gbuffer/cryptomatte.h"
#include "gbuffer/renderer_presets.h"

namespace comicpass {

/// Which channels a role was found in.
struct RoleBinding {
    std::string layer;          ///< as found in the file
    std::vector<int> channels;  ///< indices into the file's channel list
    Space space = Space::World; ///< for position and normal
    bool overridden = false;    ///< set by an override rather than the preset
    std::string cryptomatte{};  ///< the Cryptomatte whose rank-0 ID this is
    /// Why that Cryptomatte: "the file has no index pass".
    std::string cryptomatte_reason{};
    /// An index pass of whole numbers (not a Cryptomatte, nor Unreal's
    /// colour IDs): decoded rounded, as a resized file needs (see
    /// round_index_ids()).
    bool integer_ids = false;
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
    /// The Cryptomattes among the mapped channels (of the view mapped),
    /// their channel indices into the file's channel list.
    std::vector<Cryptomatte> cryptomattes;

    const std::optional<RoleBinding>& operator[](Role role) const
    {
        return roles[static_cast<int>(role)];
    }
    bool has(Role role) const { return (*this)[role].has_value(); }
};

/// Bind `role` (object or material ID) to the rank-0 IDs of the file's
/// Cryptomatte for it, if it has a full-float one; `why` (default: "the
/// file has no index pass") is what --list-aovs gives as the reason. A
/// 16-bit matte is refused with a warning in `mapping`.
bool bind_id_cryptomatte(const std::vector<ChannelInfo>& channels, Role role,
                         AovMapping& mapping, const std::string& why = "");

/// Options that steer AOV mapping.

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
                    const Metadata& metadata, const MappingOptions& options);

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
