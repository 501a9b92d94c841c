// comicpass: Cryptomatte layers, as every current renderer writes IDs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "exr/part_header.h"

#include <comicpass/roles.h>

#include "gbuffer/channels.h"

namespace comicpass {

/// One Cryptomatte of a file (https://github.com/Psyop/Cryptomatte,
/// specification 1.2): layers <name>00, <name>01, ... of (id, coverage)
/// rank pairs, described by cryptomatte/<key>/... header attributes.
struct Cryptomatte {
    std::string key;           ///< the attributes' 7-hex-digit key; "" if none
    std::string name;          ///< "CryptoObject", "crypto_material", ...
    std::string hash;          ///< "MurmurHash3_32"
    std::string conversion;    ///< "uint32_to_float32"
    int ranks = 0;             ///< rank layers found (<name>00, <name>01, ...)
    int id_channel = -1;       ///< rank 0's ID: <name>00.R (or .red)
    int coverage_channel = -1; ///< rank 0's coverage: <name>00.G
    /// Every rank's (ID, coverage) channels, rank 0 first: <name>00.R and
    /// .G, <name>00.B and .A, <name>01.R and .G, ...
    std::vector<std::pair<int, int>> rank_channels;
    /// 32-bit float: the hashes are intact. At 16 bits they are not.
    bool full_float = true;
    std::string manifest;      ///< embedded JSON manifest, if any
    std::string manifest_file; ///< sidecar manifest, relative to the EXR
};

/// The Cryptomattes a file holds: those its header declares
/// (cryptomatte/<key>/name) whose rank-0 layer exists, then layers named
/// <base>00 whose base says "crypto" and that no header declares (a header
/// lost on the way through a compositor). Channels may be R, G, B, A or
/// red, green, blue, alpha.
std::vector<Cryptomatte>
find_cryptomattes(const std::vector<ChannelInfo>& channels,
                  const Metadata& metadata);

/// The ID a Cryptomatte gives `name`, as the bits of its float:
/// MurmurHash3_x86_32 of the UTF-8 bytes (seed 0), with the exponent's
/// lowest bit flipped when the exponent is all zeros or all ones, so that
/// no ID is a denormal, an infinity or a NaN (specification 1.2).
uint32_t cryptomatte_hash(std::string_view name);

/// A Cryptomatte's names and their IDs, in the manifest's order.
struct CryptomatteManifest {
    std::vector<std::pair<std::string, uint32_t>> ids;
    std::string source; ///< "embedded", or the sidecar file's path
    /// Why the sidecar named was not read ("the sidecar manifest ... is
    /// not read: ..."): it is not beside the image, not a regular file, or
    /// too large. "" otherwise.
    std::string ignored;
    /// The first `most` names, comma-separated, then "... (N in all)".
    std::string names_text(size_t most = 12) const;
};

/// Parse a manifest: a JSON object of names and 8-digit hexadecimal IDs,
/// {"ring": "956d4cbd", ...}. Throws an input Error naming `where` and
/// what was found.
CryptomatteManifest parse_cryptomatte_manifest(std::string_view json,
                                               const std::string& where);

/// The most a sidecar manifest may hold: a million names is ~30 MB.
inline constexpr size_t max_manifest_bytes = size_t(64) << 20;

/// The manifest of `matte` in the file `exr_path`: the embedded one, else
/// its sidecar file (manif_file, relative to the EXR's folder; to the
/// current folder for standard input). Empty ids when the file has none.
/// As the specification puts sidecars beside the image, only a relative
/// path that stays in the image's folder is followed, only to a regular
/// file of at most max_manifest_bytes; any other is not read, and
/// `ignored` says why. Throws an input Error for a sidecar that is not
/// there or cannot be read or parsed.
CryptomatteManifest read_cryptomatte_manifest(const Cryptomatte& matte,
                                              const std::string& exr_path);

/// The ID role a Cryptomatte can stand for, by its name: object_id for
/// "object" or "asset", material_id for "material"; none otherwise.
std::optional<Role> cryptomatte_role(const Cryptomatte& matte);

} // namespace comicpass
