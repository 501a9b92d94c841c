// comicpass: Cryptomatte layers, as every current renderer writes IDs.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <OpenImageIO/paramlist.h>

#include <comicpass/aov_mapping.h>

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
                  const OIIO::ParamValueList& metadata);

/// The ID role a Cryptomatte can stand for, by its name: object_id for
/// "object" or "asset", material_id for "material"; none otherwise.
std::optional<Role> cryptomatte_role(const Cryptomatte& matte);

} // namespace comicpass
