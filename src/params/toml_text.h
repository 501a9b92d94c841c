// comicpass: a TOML text read before toml++ parses it (internal). toml++
// builds a table per segment of a dotted key or header and frees its tree
// recursively, so a look file of 30,000 segments would exhaust the stack
// before anything could check the tree: toml_nesting() bounds the depth
// first. And toml++ 3.3 reaches __builtin_unreachable (undefined
// behaviour) on some characters past ASCII wherever it asks whether they
// are whitespace: toml_ascii() hands it a text with none.
#pragma once

#include <string>
#include <string_view>

namespace comicpass {

struct TomlNesting {
    int depth = 0; ///< of the deepest value, its tables and arrays counted
    int line = 1;  ///< where it is
};

/// An upper bound on the nesting of the tree toml++ parses from `text`
/// (exact for valid TOML); `a = 1` is 1 deep, `[x] a.b = 1` 3 deep.
TomlNesting toml_nesting(std::string_view text);

/// The same document in ASCII alone, on the same lines: in strings (and
/// quoted keys) each character past ASCII as its \\u or \\U escape, literal
/// strings as the basic strings of the same value, in comments each such
/// character as '?'. Throws a usage Error naming `file` and the line for
/// one anywhere else (TOML allows them nowhere else) or for bytes that are
/// not UTF-8.
std::string toml_ascii(std::string_view text, const std::string& file);

} // namespace comicpass
