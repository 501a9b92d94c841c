// comicpass fuzz target: Cryptomatte manifests (JSON of names and IDs), as
// read from a header or a sidecar file, and the names matched against
// selector patterns taken from the same input. Bad text may only give an
// Error.
// An input whose first line is "path:NAME" is a sidecar's manif_file
// instead, read beside an image in a folder that holds a FIFO, a link to
// /dev/zero, a folder and a good manifest, with another manifest just
// outside it: the one outside must never be read, and nothing may block.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fnmatch.h>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <comicpass/error.h>

#include "gbuffer/cryptomatte.h"

using namespace comicpass;

namespace {

std::filesystem::path sandbox; // removed at exit

// The image's folder, made once per process.
const std::string& sidecar_folder()
{
    static const std::string folder = [] {
        const std::filesystem::path root =
            std::filesystem::temp_directory_path() /
            ("comicpass-fuzz-sidecars-" + std::to_string(::getpid()));
        std::filesystem::remove_all(root);
        sandbox = root;
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(sandbox, ec);
        });
        std::filesystem::create_directories(root / "image" / "below");
        std::ofstream(root / "outside.json") << fmt::format(
            "{{\"OUTSIDE\": \"{:08x}\"}}", cryptomatte_hash("OUTSIDE"));
        std::ofstream(root / "image" / "ok.json") << fmt::format(
            "{{\"ring\": \"{:08x}\"}}", cryptomatte_hash("ring"));
        std::filesystem::copy_file(root / "image" / "ok.json",
                                   root / "image" / "below" / "ok.json");
        ::mkfifo((root / "image" / "fifo.json").c_str(), 0600);
        std::filesystem::create_symlink("/dev/zero",
                                        root / "image" / "zero.json");
        std::filesystem::create_directory(root / "image" / "folder.json");
        return (root / "image").string();
    }();
    return folder;
}

void read_sidecar(const std::string& name)
{
    Cryptomatte matte;
    matte.name = "CryptoObject";
    matte.key = "0000000";
    matte.manifest_file = name;
    const CryptomatteManifest m =
        read_cryptomatte_manifest(matte, sidecar_folder() + "/image.exr");
    for (const auto& entry : m.ids)
        if (entry.first == "OUTSIDE")
            std::abort(); // read from outside the image's folder
}

void parse_manifest(const std::string& text)
{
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
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        const std::string text(reinterpret_cast<const char*>(data), size);
        if (text.rfind("path:", 0) == 0)
            read_sidecar(text.substr(5, text.find('\n') - 5));
        else
            parse_manifest(text);
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
