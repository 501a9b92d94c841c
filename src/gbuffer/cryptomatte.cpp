// comicpass: find the Cryptomattes of a file from its header and channels.
#include "gbuffer/cryptomatte.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <comicpass/error.h>

#include "util/files.h"
#include "util/text.h"

namespace comicpass {

namespace {

// The index of a layer's channel named by any of `names`, or -1.
int find_channel(const std::vector<ChannelInfo>& channels,
                 const std::string& layer,
                 std::initializer_list<const char*> names)
{
    for (const char* name : names)
        for (int i = 0; i < int(channels.size()); ++i)
            if (channels[size_t(i)].layer == layer &&
                text::iequals(channels[size_t(i)].component, name))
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
    return fmt::format("{}{:02d}", name, rank);
}

// The rank layers of `matte.name`, if its rank 0 exists.
bool bind_channels(const std::vector<ChannelInfo>& channels, Cryptomatte& matte)
{
    const std::string first = rank_layer(matte.name, 0);
    matte.id_channel = find_channel(channels, first, {"R", "red"});
    matte.coverage_channel = find_channel(channels, first, {"G", "green"});
    if (matte.id_channel < 0 || matte.coverage_channel < 0)
        return false;
    while (has_layer(channels, rank_layer(matte.name, matte.ranks))) {
        const std::string layer = rank_layer(matte.name, matte.ranks);
        const std::pair<int, int> low = {
            find_channel(channels, layer, {"R", "red"}),
            find_channel(channels, layer, {"G", "green"})};
        const std::pair<int, int> high = {
            find_channel(channels, layer, {"B", "blue"}),
            find_channel(channels, layer, {"A", "alpha"})};
        for (const std::pair<int, int>& rank : {low, high})
            if (rank.first >= 0 && rank.second >= 0)
                matte.rank_channels.push_back(rank);
        ++matte.ranks;
    }
    matte.full_float =
        channels[size_t(matte.id_channel)].format == SampleType::Float;
    return true;
}

// Up to `most` bytes of `fd`, to its end; false on a read error.
bool read_at_most(int fd, size_t most, std::string& out)
{
    char buffer[65536];
    while (out.size() < most) {
        const ssize_t n =
            ::read(fd, buffer, std::min(sizeof(buffer), most - out.size()));
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0)
            return false;
        if (n == 0)
            break;
        out.append(buffer, size_t(n));
    }
    return true;
}

} // namespace

std::vector<Cryptomatte>
find_cryptomattes(const std::vector<ChannelInfo>& channels,
                  const Metadata& metadata)
{
    std::vector<Cryptomatte> found;
    // Declared: cryptomatte/<key>/name, hash, conversion, manifest,
    // manif_file.
    for (const auto& [attr, value] : metadata.strings()) {
        if (!text::istarts_with(attr, "cryptomatte/") ||
            !text::iends_with(attr, "/name") || attr.size() < 17 ||
            !metadata.exr().findTypedAttribute<Imf::StringAttribute>(attr))
            continue;
        Cryptomatte matte;
        matte.key = attr.substr(12, attr.size() - 12 - 5);
        matte.name = value;
        const std::string prefix = "cryptomatte/" + matte.key + "/";
        matte.hash = metadata.string(prefix + "hash");
        matte.conversion = metadata.string(prefix + "conversion");
        matte.manifest = metadata.string(prefix + "manifest");
        matte.manifest_file = metadata.string(prefix + "manif_file");
        if (bind_channels(channels, matte))
            found.push_back(std::move(matte));
    }
    // Undeclared: <base>00 layers whose base says what they are.
    for (const std::string& layer : layer_names(channels)) {
        if (layer.size() < 3 || !text::iends_with(layer, "00"))
            continue;
        Cryptomatte matte;
        matte.name = layer.substr(0, layer.size() - 2);
        if (!text::icontains(matte.name, "crypto") ||
            std::any_of(found.begin(), found.end(), [&](const Cryptomatte& c) {
                return c.name == matte.name;
            }))
            continue;
        if (bind_channels(channels, matte))
            found.push_back(std::move(matte));
    }
    return found;
}

uint32_t cryptomatte_hash(std::string_view name)
{
    // MurmurHash3_x86_32 (Austin Appleby, public domain), seed 0.
    const auto rotl = [](uint32_t x, int r) {
        return (x << r) | (x >> (32 - r));
    };
    const uint32_t c1 = 0xcc9e2d51, c2 = 0x1b873593;
    const auto* bytes = reinterpret_cast<const unsigned char*>(name.data());
    const size_t blocks = name.size() / 4;
    uint32_t h = 0;
    for (size_t i = 0; i < blocks; ++i) {
        uint32_t k = uint32_t(bytes[4 * i]) | uint32_t(bytes[4 * i + 1]) << 8 |
                     uint32_t(bytes[4 * i + 2]) << 16 |
                     uint32_t(bytes[4 * i + 3]) << 24;
        k = rotl(k * c1, 15) * c2;
        h = rotl(h ^ k, 13) * 5 + 0xe6546b64;
    }
    const unsigned char* tail = bytes + 4 * blocks;
    uint32_t k = 0;
    switch (name.size() & 3) {
    case 3:
        k ^= uint32_t(tail[2]) << 16;
        [[fallthrough]];
    case 2:
        k ^= uint32_t(tail[1]) << 8;
        [[fallthrough]];
    case 1:
        k ^= uint32_t(tail[0]);
        h ^= rotl(k * c1, 15) * c2;
    }
    h ^= uint32_t(name.size());
    h ^= h >> 16;
    h *= 0x85ebca6b;
    h ^= h >> 13;
    h *= 0xc2b2ae35;
    h ^= h >> 16;
    // Keep the float an ordinary number.
    const uint32_t exponent = (h >> 23) & 0xff;
    if (exponent == 0 || exponent == 0xff)
        h ^= 1u << 23;
    return h;
}

std::string CryptomatteManifest::names_text(size_t most) const
{
    std::vector<std::string> names;
    for (const auto& entry : ids) {
        if (names.size() == most) {
            names.push_back(fmt::format("... ({} in all)", ids.size()));
            break;
        }
        names.push_back("'" + entry.first + "'"); // names may hold commas
    }
    return text::join(names, ", ");
}

CryptomatteManifest parse_cryptomatte_manifest(std::string_view json,
                                               const std::string& where)
{
    const auto bad = [&](const std::string& what) {
        fail(ErrorKind::Input,
             "{}: {}; expected a JSON object of names and 8-digit hexadecimal "
             "IDs, such as {{\"ring\": \"956d4cbd\"}}",
             where, what);
    };
    nlohmann::ordered_json doc;
    try {
        doc = nlohmann::ordered_json::parse(json.begin(), json.end());
    } catch (const nlohmann::json::exception& e) {
        bad(fmt::format("the manifest is not valid JSON ({})", e.what()));
    }
    if (!doc.is_object())
        bad(fmt::format("the manifest is a JSON {}", doc.type_name()));
    CryptomatteManifest manifest;
    for (const auto& [name, value] : doc.items()) {
        const std::string* hex = value.get_ptr<const std::string*>();
        unsigned long id = 0;
        size_t used = 0;
        bool ok = hex && !hex->empty() && hex->size() <= 8;
        if (ok) {
            try {
                id = std::stoul(*hex, &used, 16);
            } catch (const std::exception&) {
                ok = false;
            }
        }
        if (!ok || used != hex->size())
            bad(fmt::format("the ID of '{}' is {}", name, value.dump()));
        manifest.ids.emplace_back(name, uint32_t(id));
    }
    return manifest;
}

CryptomatteManifest read_cryptomatte_manifest(const Cryptomatte& matte,
                                              const std::string& exr_path)
{
    const std::string where =
        fmt::format("{}: Cryptomatte '{}'", exr_path, matte.name);
    if (!matte.manifest.empty()) {
        CryptomatteManifest m =
            parse_cryptomatte_manifest(matte.manifest, where + " manifest");
        m.source = "embedded";
        return m;
    }
    if (matte.manifest_file.empty())
        return {};
    const std::string attribute = "cryptomatte/" +
                                  (matte.key.empty() ? "<key>" : matte.key) +
                                  "/manif_file";
    CryptomatteManifest ignored;
    const auto ignore = [&](const std::string& why) {
        ignored.ignored = fmt::format(
            "the sidecar manifest '{}' ({}) is not read: {}; expected a file "
            "beside the image, as the Cryptomatte specification has it",
            matte.manifest_file, attribute, why);
        return ignored;
    };
    const std::filesystem::path name(matte.manifest_file);
    if (name.is_absolute())
        return ignore("it is an absolute path");
    for (const std::filesystem::path& part : name)
        if (part == "..")
            return ignore("it leads out of the image's folder ('..')");
    std::string folder =
        exr_path == "<stdin>"
            ? std::string()
            : std::filesystem::path(exr_path).parent_path().string();
    const std::string path = folder.empty()
                                 ? matte.manifest_file
                                 : folder + "/" + matte.manifest_file;
    // Non-blocking, so a FIFO is refused instead of waited on.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        fail(ErrorKind::Input,
             "{} has its manifest in the sidecar file '{}', which cannot be "
             "read at '{}': {}; expected it beside the EXR",
             where, matte.manifest_file, path, std::strerror(errno));
    std::string text;
    std::string refused;
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))
        refused = "it is " + file_kind(st.st_mode) + ", not a regular file";
    else if (size_t(st.st_size) > max_manifest_bytes)
        refused = fmt::format("it holds {} bytes; a manifest may hold at most "
                              "{} MB",
                              st.st_size, max_manifest_bytes >> 20);
    else if (!read_at_most(fd, max_manifest_bytes + 1, text))
        refused = std::string("reading it failed: ") + std::strerror(errno);
    else if (text.size() > max_manifest_bytes)
        refused = fmt::format("it holds more than {} MB, the most a manifest "
                              "may hold",
                              max_manifest_bytes >> 20);
    ::close(fd);
    if (!refused.empty())
        return ignore(refused);
    CryptomatteManifest m = parse_cryptomatte_manifest(text, path);
    m.source = path;
    return m;
}

std::optional<Role> cryptomatte_role(const Cryptomatte& matte)
{
    if (text::icontains(matte.name, "object") ||
        text::icontains(matte.name, "asset"))
        return Role::ObjectId;
    if (text::icontains(matte.name, "material"))
        return Role::MaterialId;
    return std::nullopt;
}

} // namespace comicpass
