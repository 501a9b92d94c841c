// comicpass: the registry of passes. Adding a pass is its own file in this
// folder (CMake lists the folder) that defines `PassInfo NAME_pass_info()`,
// plus its name in the list below.
#include "passes/pass.h"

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

} // namespace comicpass
