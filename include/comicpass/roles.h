// comicpass: the semantic roles a G-buffer channel can play.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace comicpass {

/// A semantic role: what a group of channels means, independent of what a
/// renderer calls it.
enum class Role {
    Position,
    Normal,
    Uv,
    Depth,
    Albedo,
    DiffuseLight,
    SpecularLight,
    SpecularColor,
    ObjectId,
    MaterialId,
    Beauty,
    Alpha,
};

/// Number of roles, for tables indexed by role.
constexpr int role_count = 12;

/// All roles, in declaration order.
const std::vector<Role>& all_roles();

/// The user-facing name: "position", "diffuse_light", ...
std::string_view role_name(Role role);

/// Parse a user-facing role name; nullopt if unknown.
std::optional<Role> role_from_name(std::string_view name);

/// Channels the role holds: 3 for position, 2 for uv, 1 for depth, ...
int role_channel_count(Role role);

/// True for roles holding colour (albedo, beauty, light passes), which are
/// colour managed; false for data (position, normal, uv, depth, ids, alpha),
/// which must never be colour converted.
bool role_is_color(Role role);

/// Comma-separated list of role names, for messages.
std::string role_list(const std::vector<Role>& roles);

/// The role named `name`, given by `what` ("--aov albedo=X", "aovs"); a
/// colour role only when `colour_only`. Throws a usage Error listing the
/// roles expected.
Role role_named(std::string_view name, const std::string& what,
                bool colour_only = false);

/// Whether the file a plan or pass is declared for has a role.
using RoleQuery = std::function<bool(Role)>;

} // namespace comicpass
