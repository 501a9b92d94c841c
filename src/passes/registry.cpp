// comicpass: the registry of passes. Adding a pass is its own file in this
// folder (CMake lists the folder) that defines `PassInfo NAME_pass_info()`,
// plus its name in the list below.
#include "passes/pass.h"

#include "passes/common/lighting.h"

// Compositing order: base colour first, outlines last (on top).
#define COMICPASS_PASSES(X) X(flat) X(shade) X(dots) X(halftone) X(outline)

namespace comicpass {

#define COMICPASS_DECLARE(name) PassInfo name##_pass_info();
COMICPASS_PASSES(COMICPASS_DECLARE)
#undef COMICPASS_DECLARE

const std::vector<PassInfo>& pass_registry()
{
#define COMICPASS_ENTRY(name) name##_pass_info(),
    static const std::vector<PassInfo> registry = {
        COMICPASS_PASSES(COMICPASS_ENTRY)};
#undef COMICPASS_ENTRY
    return registry;
}

const std::vector<ParamDef>& all_param_defs()
{
    static const std::vector<ParamDef> defs = [] {
        // How pixel sizes scale with the frame, then the scene's light:
        // groups of their own that the passes read.
        std::vector<ParamDef> all = size_table().defs();
        all.insert(all.end(), light_table().defs().begin(),
                   light_table().defs().end());
        for (const PassInfo& info : pass_registry())
            all.insert(all.end(), info.params->begin(), info.params->end());
        return all;
    }();
    return defs;
}

} // namespace comicpass
