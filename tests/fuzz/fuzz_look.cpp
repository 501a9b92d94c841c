// comicpass fuzz target: look files (TOML) against the parameter table.
// Bad text may only give an Error.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <comicpass/error.h>
#include <comicpass/params.h>
#include <comicpass/plan.h>

using namespace comicpass;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        ParamSet params(all_param_defs());
        std::vector<std::string> passes;
        apply_look_text(std::string(reinterpret_cast<const char*>(data), size),
                        "<fuzz>.toml", params, &passes);
        // The look must also make a plan, or say why not.
        const Plan plan(passes.empty() ? Plan::default_passes() : passes,
                        params);
    } catch (const Error&) {
        // A clear error is the right answer to bad input.
    }
    return 0;
}
