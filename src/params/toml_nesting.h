// comicpass: how deep a TOML text's tables and arrays nest, read from the
// text before it is parsed (internal). toml++ builds a table per segment
// of a dotted key or header and frees its tree recursively, so a look file
// of 30,000 segments would exhaust the stack before anything could check
// the tree; this bounds the depth first.
#pragma once

#include <string_view>

namespace comicpass {

struct TomlNesting {
    int depth = 0; ///< of the deepest value, its tables and arrays counted
    int line = 1;  ///< where it is
};

/// An upper bound on the nesting of the tree toml++ parses from `text`
/// (exact for valid TOML); `a = 1` is 1 deep, `[x] a.b = 1` 3 deep.
TomlNesting toml_nesting(std::string_view text);

} // namespace comicpass
