// comicpass fuzz target: Cryptomatte manifests (JSON of names and IDs), as
// read from a header or a sidecar file, and the names matched against
// selector patterns taken from the same input. Bad text may only give an
// Error.
#include <cstddef>
#include <cstdint>
#include <fnmatch.h>
#include <string>

#include <comicpass/error.h>

#include "gbuffer/cryptomatte.h"

using namespace comicpass;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        const std::string text(reinterpret_cast<const char*>(data), size);
        const CryptomatteManifest manifest =
            parse_cryptomatte_manifest(text, "<fuzz>.json");
        // Each name hashes; the first name, as a glob, is matched against
        // every name, as a selector's pattern would be.
        const std::string pattern =
            manifest.ids.empty() ? std::string("*") : manifest.ids[0].first;
        size_t matched = 0;
        for (const auto& [name, id] : manifest.ids) {
            matched += cryptomatte_hash(name) == id;
            matched += ::fnmatch(pattern.c_str(), name.c_str(), 0) == 0;
        }
        (void)manifest.names_text();
        (void)matched;
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
