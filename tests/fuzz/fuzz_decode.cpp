// comicpass fuzz target, stage 2: decoding every role the file maps, whole
// and in rows, with the data window capped at 64 x 64 so each input is
// quick. Bad bytes may only give an Error.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <comicpass/error.h>

#include "gbuffer/gbuffer_file.h"

using namespace comicpass;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        GBufferFile file = GBufferFile::open_memory(
            "<fuzz>", std::vector<unsigned char>(data, data + size), 64 * 64);
        const AovMapping mapping = file.map_aovs({});
        std::vector<RoleRequest> roles;
        for (Role role : all_roles())
            if (mapping.has(role))
                roles.push_back({role, size % 3 == 0   ? Storage::Half
                                       : size % 3 == 1 ? Storage::Luminance
                                                       : Storage::Float});
        const GBufferDecoder decoder = file.decoder(mapping, roles);
        if (size % 2) {
            decoder.read_all();
        } else {
            GBuffer window = decoder.make_window(16);
            const Region& dw = window.data_window();
            for (int y = dw.ybegin; y < dw.yend; y += 16) {
                const int end = std::min(dw.yend, y + 16);
                const int first = window.slide_rows(y, end);
                decoder.read_rows(window, first, end);
            }
        }
        for (int part = 0; part < file.part_count(); ++part)
            file.read_native(part, file.part(part).data_window.ybegin,
                             file.part(part).data_window.ybegin + 1);
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
