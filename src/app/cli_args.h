// comicpass: the command line checked against the option table before it
// is parsed (internal).
#pragma once

#include <string>
#include <vector>

namespace comicpass {

/// Throws a usage Error with a message of comicpass's own for each usual
/// mistake: an unknown option (with "did you mean"), a short option
/// written -o=x, a missing value, KEY VALUE where KEY=VALUE is expected,
/// a number that is not one or is out of range, an option given twice
/// that is taken once, two inputs, --quiet with --verbose, two listings.
/// `args` are the words after the program's name.
void check_arguments(const std::vector<std::string>& args);

} // namespace comicpass
