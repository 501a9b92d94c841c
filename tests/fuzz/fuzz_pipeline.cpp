// comicpass fuzz target, stage 3: arbitrary bytes through the in-memory
// EXR read path (IOMemReader), AOV mapping, decoding, the full pass
// pipeline and the EXR writer on tiny frames (64 x 64 at most): the
// production render_file(), alternately on the whole frame and streamed in
// 16-row strips, and every fourth input to an SVG (the outline's edges
// chained into strokes and drawn as shapes), and every third with the outline
// as brushed strokes.
// The only acceptable outcome for bad bytes is a comicpass::Error.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

#include <comicpass/color.h>
#include <comicpass/error.h>
#include <comicpass/plan.h>
#include <comicpass/render.h>

#include "gbuffer/gbuffer_file.h"
#include "pipeline/render_file.h"

using namespace comicpass;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const ColorManagement color;
    static const Plan plan(Plan::default_passes(), ParamSet(all_param_defs()));
    static const ParamSet brushed_params = [] {
        ParamSet params(all_param_defs());
        params.set("outline.style", "strokes", "fuzz");
        return params;
    }();
    static const Plan brushed(Plan::default_passes(), brushed_params);
    static const WarningList warnings;
    try {
        // Tiny images only: a header claiming more is refused up front.
        GBufferFile file = GBufferFile::open_memory(
            "<fuzz>", std::vector<unsigned char>(data, data + size), 64 * 64);
        RenderSettings settings;
        settings.plan = &plan;
        if (size % 3 == 1) { // brushed strokes over the whole frame
            settings.plan = &brushed;
            settings.params = &brushed_params;
        }
        settings.warnings = &warnings;
        settings.threads = 1;
        settings.strips = size % 2 ? StripMode::Always : StripMode::Never;
        settings.strip_rows = 16;
        OutputOptions out;
        static const std::string svg =
            (std::filesystem::temp_directory_path() /
             ("comicpass_fuzz_" + std::to_string(::getpid()) + ".svg"))
                .string();
        out.path = size % 4 == 3 ? svg : "-";
        out.masks = out.path == "-";
        out.threads = 1;
        render_file(file, settings, color, 1, out);
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
