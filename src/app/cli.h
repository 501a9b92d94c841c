// comicpass: the command-line front end (internal).
#pragma once

namespace comicpass {

/// Run the command line; returns the process exit code. This is the only
/// place that prints errors or chooses exit codes.
int run_cli(int argc, char** argv);

} // namespace comicpass
