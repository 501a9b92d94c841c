// comicpass: role names and shapes.
#include <comicpass/roles.h>

#include <comicpass/error.h>

#include <array>

namespace comicpass {

namespace {

struct RoleInfo {
    Role role;
    const char* name;
    int channels;
    bool color;
};

// Indexed by Role.
constexpr std::array<RoleInfo, role_count> role_infos = {{
    {Role::Position, "position", 3, false},
    {Role::Normal, "normal", 3, false},
    {Role::Uv, "uv", 2, false},
    {Role::Depth, "depth", 1, false},
    {Role::Albedo, "albedo", 3, true},
    {Role::DiffuseLight, "diffuse_light", 3, true},
    {Role::SpecularLight, "specular_light", 3, true},
    {Role::SpecularColor, "specular_color", 3, true},
    {Role::ObjectId, "object_id", 1, false},
    {Role::MaterialId, "material_id", 1, false},
    {Role::Beauty, "beauty", 3, true},
    {Role::Alpha, "alpha", 1, false},
}};

} // namespace

const std::vector<Role>& all_roles()
{
    static const std::vector<Role> roles = [] {
        std::vector<Role> r;
        for (const RoleInfo& info : role_infos)
            r.push_back(info.role);
        return r;
    }();
    return roles;
}

std::string_view role_name(Role role)
{
    return role_infos[static_cast<int>(role)].name;
}

std::optional<Role> role_from_name(std::string_view name)
{
    for (const RoleInfo& info : role_infos)
        if (name == info.name)
            return info.role;
    return std::nullopt;
}

int role_channel_count(Role role)
{
    return role_infos[static_cast<int>(role)].channels;
}

bool role_is_color(Role role)
{
    return role_infos[static_cast<int>(role)].color;
}

std::string role_list(const std::vector<Role>& roles)
{
    std::string out;
    for (Role r : roles) {
        if (!out.empty())
            out += ", ";
        out += role_name(r);
    }
    return out;
}

Role role_named(std::string_view name, const std::string& what,
                bool colour_only)
{
    const std::optional<Role> role = role_from_name(name);
    if (role && (!colour_only || role_is_color(*role)))
        return *role;
    std::vector<Role> expected;
    for (Role r : all_roles())
        if (!colour_only || role_is_color(r))
            expected.push_back(r);
    if (colour_only)
        fail(ErrorKind::Usage,
             "{}: '{}' is not a colour role (data passes are never colour "
             "converted); expected one of: {}",
             what, name, role_list(expected));
    fail(ErrorKind::Usage, "{}: unknown role '{}'; expected one of: {}", what,
         name, role_list(expected));
}

} // namespace comicpass
