// comicpass fuzz target: look files (TOML), their per-object looks
// included, against the parameter table.
// Bad text may only give an Error; the nesting read from the text
// (toml_nesting) must never be below the depth of the tree toml++ parses,
// and what toml++ is given (toml_ascii) must be ASCII.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include <comicpass/error.h>
#include <comicpass/object_looks.h>
#include <comicpass/params.h>
#include <comicpass/plan.h>

#include "params/toml_text.h"

using namespace comicpass;

namespace {

// The depth of the deepest value in the tree, walked without recursion.
int tree_depth(const toml::table& root)
{
    int deepest = 0;
    std::vector<std::pair<const toml::node*, int>> pending = {{&root, 0}};
    while (!pending.empty()) {
        const auto [node, depth] = pending.back();
        pending.pop_back();
        deepest = std::max(deepest, depth);
        if (const toml::table* t = node->as_table())
            for (const auto& entry : *t)
                pending.push_back({&entry.second, depth + 1});
        else if (const toml::array* a = node->as_array())
            for (const toml::node& element : *a)
                pending.push_back({&element, depth + 1});
    }
    return deepest;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string text(reinterpret_cast<const char*>(data), size);
    const TomlNesting bound = toml_nesting(text);
    // Shallow enough for toml++ to build and free: the bound must hold,
    // and what toml++ is given must be ASCII.
    if (bound.depth <= 200) {
        try {
            const std::string ascii = toml_ascii(text, "<fuzz>.toml");
            for (char c : ascii)
                if (static_cast<unsigned char>(c) >= 0x80)
                    std::abort();
            const toml::table tree = toml::parse(ascii);
            if (tree_depth(tree) > bound.depth)
                std::abort();
        } catch (const toml::parse_error&) {
        } catch (const Error&) {
        }
    }
    try {
        ParamSet params(all_param_defs());
        std::vector<std::string> passes;
        std::vector<ObjectLook> object_looks;
        apply_look_text(text, "<fuzz>.toml", params, &passes, &object_looks);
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
