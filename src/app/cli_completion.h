// comicpass: shell completion scripts, generated from the option and
// parameter tables (internal).
#pragma once

#include <string>

namespace comicpass {

/// --print-completion SHELL: the bash or zsh completion script. Throws a
/// usage Error for another shell.
std::string completion_script(const std::string& shell);

} // namespace comicpass
