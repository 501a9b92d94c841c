// A program embedding comicpass through its installed package: one frame,
// the default look, to the output named; then the same frame in memory,
// from one plane per channel of a flat grey G-buffer.
#include <cstdio>

#include <comicpass/memory.h>
#include <comicpass/plan.h>
#include <comicpass/render.h>

int main(int argc, char** argv)
{
    if (argc != 3)
        return 2;
    using namespace comicpass;
    try {
        const ParamSet params(all_param_defs());
        const Plan plan(Plan::default_passes(), params);
        const ColorManagement color;
        const WarningList warnings;
        RenderSettings settings;
        settings.plan = &plan;
        settings.params = &params;
        settings.warnings = &warnings;
        const FrameReport report =
            render_frame(settings, color, {1, argv[1], argv[2]});
        std::printf("rendered %s in %.3f s\n", argv[2], report.seconds);
        // A 4x4 grey card's albedo as planes, flat-shaded: the frame comes
        // back in memory.
        const float grey[16] = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f,
                                0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
        GBufferPlanes planes;
        planes.width = planes.height = 4;
        for (const char* name : {"albedo.R", "albedo.G", "albedo.B", "A"})
            planes.channels.push_back({name, grey});
        const Plan flat({"flat"}, params);
        settings.plan = &flat;
        const RenderedImage image =
            render_image(settings, color, {"", planes_exr(planes), "card"});
        if (image.rgba.size() != 4 * 4 * 4 || !(image.rgba[3] > 0.0f))
            return 1;
        std::printf("rendered planes: %dx%d\n", image.width, image.height);
    } catch (const Error& e) {
        std::fprintf(stderr, "consumer: %s\n", e.what());
        return 1;
    }
    return 0;
}
