// comicpass fuzz target, stage 1: the header guards, the part and channel
// list, view and Cryptomatte detection and AOV mapping, without decoding a
// pixel (thousands of inputs a second). Bad bytes may only give an Error.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <comicpass/error.h>

#include "gbuffer/cryptomatte.h"
#include "gbuffer/gbuffer_file.h"

using namespace comicpass;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        GBufferFile file = GBufferFile::open_memory(
            "<fuzz>", std::vector<unsigned char>(data, data + size), 256 * 256);
        for (const std::string& view : file.views()) {
            MappingOptions options;
            options.view = view;
            file.map_aovs(options);
        }
        file.map_aovs({});
        find_cryptomattes(file.channels(), file.part(0).metadata);
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
