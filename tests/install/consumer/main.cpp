// A program embedding comicpass through its installed package: one frame,
// the default look, to the output named.
#include <cstdio>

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
    } catch (const Error& e) {
        std::fprintf(stderr, "consumer: %s\n", e.what());
        return 1;
    }
    return 0;
}
