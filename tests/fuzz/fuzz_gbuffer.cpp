// comicpass fuzz target: arbitrary bytes through the in-memory EXR read
// path (IOMemReader), AOV mapping, decoding and the full pass pipeline.
// The only acceptable outcome for bad bytes is a comicpass::Error.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/frame_writer.h>
#include <comicpass/gbuffer_reader.h>
#include <comicpass/pipeline.h>

using namespace comicpass;

extern "C" int
LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const ColorManagement color;
    static const ParamSet params(all_param_defs());
    try {
        // Small images only: a header claiming more is refused up front.
        GBufferFile file = GBufferFile::open_memory(
            "<fuzz>", std::vector<unsigned char>(data, data + size), 256 * 256);
        AovMapping mapping = file.map_aovs({});
        Pipeline pipeline(Pipeline::default_passes(), params);
        GBuffer gb = file.read(mapping, pipeline.roles_to_decode(file, mapping));
        color.convert_inputs(gb, 1);
        Frame frame = pipeline.run(gb, 1, color);
        OutputOptions out;
        out.path = "-";
        out.masks = true;
        encode_exr(frame, file, out, color);
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
