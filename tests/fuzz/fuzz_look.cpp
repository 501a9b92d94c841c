// comicpass fuzz target: look files (TOML), their per-object looks
// included, against the parameter table.
// Bad text may only give an Error.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <comicpass/error.h>
#include <comicpass/object_looks.h>
#include <comicpass/params.h>
#include <comicpass/plan.h>

using namespace comicpass;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        ParamSet params(all_param_defs());
        std::vector<std::string> passes;
        std::vector<ObjectLook> object_looks;
        apply_look_text(std::string(reinterpret_cast<const char*>(data), size),
                        "<fuzz>.toml", params, &passes, &object_looks);
        // The look must also make a plan, and so must each object look, or
        // say why not.
        if (passes.empty())
            passes = Plan::default_passes();
        const Plan plan(passes, params);
        check_object_looks(object_looks, params, passes);
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
