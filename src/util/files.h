// comicpass: what kind of file a path is, for refusing the kinds a reader
// would block on (a FIFO), never finish (a device) or misread (a folder)
// (internal).
#pragma once

#include <string>
#include <sys/types.h>

namespace comicpass {

/// "a folder", "a FIFO", "a device", "a socket"; "a regular file".
std::string file_kind(mode_t mode);

/// file_kind() of what is at `path` (links followed) when it is there but
/// is not a regular file; "" for a regular file or nothing there.
std::string special_file_kind(const std::string& path);

} // namespace comicpass
