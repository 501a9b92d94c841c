// comicpass: find the Cryptomattes of a file from its header and channels.
#include <comicpass/cryptomatte.h>

#include <algorithm>

#include <OpenImageIO/strutil.h>

namespace comicpass {

namespace Strutil = OIIO::Strutil;

namespace {

// The index of a layer's channel named by any of `names`, or -1.
int find_channel(const std::vector<ChannelInfo>& channels,
                 const std::string& layer,
                 std::initializer_list<const char*> names)
{
    for (const char* name : names)
        for (int i = 0; i < int(channels.size()); ++i)
            if (channels[size_t(i)].layer == layer &&
                Strutil::iequals(channels[size_t(i)].component, name))
                return i;
    return -1;
}

bool has_layer(const std::vector<ChannelInfo>& channels,
               const std::string& layer)
{
    return std::any_of(channels.begin(), channels.end(),
                       [&](const ChannelInfo& c) { return c.layer == layer; });
}

std::string rank_layer(const std::string& name, int rank)
{
    return Strutil::fmt::format("{}{:02d}", name, rank);
}

// The rank layers of `matte.name`, if its rank 0 exists.
bool bind_channels(const std::vector<ChannelInfo>& channels, Cryptomatte& matte)
{
    const std::string first = rank_layer(matte.name, 0);
    matte.id_channel = find_channel(channels, first, {"R", "red"});
    matte.coverage_channel = find_channel(channels, first, {"G", "green"});
    if (matte.id_channel < 0 || matte.coverage_channel < 0)
        return false;
    while (has_layer(channels, rank_layer(matte.name, matte.ranks)))
        ++matte.ranks;
    matte.full_float =
        channels[size_t(matte.id_channel)].format == OIIO::TypeFloat;
    return true;
}

} // namespace

std::vector<Cryptomatte>
find_cryptomattes(const std::vector<ChannelInfo>& channels,
                  const OIIO::ParamValueList& metadata)
{
    std::vector<Cryptomatte> found;
    // Declared: cryptomatte/<key>/name, hash, conversion, manifest,
    // manif_file.
    for (const OIIO::ParamValue& p : metadata) {
        const std::string attr = p.name().string();
        if (!Strutil::istarts_with(attr, "cryptomatte/") ||
            !Strutil::iends_with(attr, "/name") || p.type() != OIIO::TypeString)
            continue;
        Cryptomatte matte;
        matte.key = attr.substr(12, attr.size() - 12 - 5);
        matte.name = p.get_string();
        const std::string prefix = "cryptomatte/" + matte.key + "/";
        matte.hash = metadata.get_string(prefix + "hash");
        matte.conversion = metadata.get_string(prefix + "conversion");
        matte.manifest = metadata.get_string(prefix + "manifest");
        matte.manifest_file = metadata.get_string(prefix + "manif_file");
        if (bind_channels(channels, matte))
            found.push_back(std::move(matte));
    }
    // Undeclared: <base>00 layers whose base says what they are.
    for (const std::string& layer : layer_names(channels)) {
        if (layer.size() < 3 || !Strutil::iends_with(layer, "00"))
            continue;
        Cryptomatte matte;
        matte.name = layer.substr(0, layer.size() - 2);
        if (!Strutil::icontains(matte.name, "crypto") ||
            std::any_of(found.begin(), found.end(), [&](const Cryptomatte& c) {
                return c.name == matte.name;
            }))
            continue;
        if (bind_channels(channels, matte))
            found.push_back(std::move(matte));
    }
    return found;
}

std::optional<Role> cryptomatte_role(const Cryptomatte& matte)
{
    if (Strutil::icontains(matte.name, "object") ||
        Strutil::icontains(matte.name, "asset"))
        return Role::ObjectId;
    if (Strutil::icontains(matte.name, "material"))
        return Role::MaterialId;
    return std::nullopt;
}

} // namespace comicpass
