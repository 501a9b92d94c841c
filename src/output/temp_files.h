// comicpass: the temporary files of the writes in progress, which a signal
// handler removes (internal). Every output is written under a hidden
// temporary name in its folder and renamed into place when finished.
#pragma once

#include <string>

namespace comicpass {

/// The hidden temporary name an output at `path` is written under: in the
/// same folder, so the final rename is atomic, and unique to this process
/// and write: .<name>.comicpass-<host>-<pid>-<n>.tmp.
std::string temp_path_for(const std::string& path);

/// Whether `name` is a temporary file of this naming scheme left by a
/// process of `host` that `running` says is gone (a SIGKILL, a crash).
bool is_stale_temp_file(const std::string& name, const std::string& host,
                        bool (*running)(long pid));

/// Removes the temporary files in `folder` that a run killed before it
/// could remove them left: this scheme's, of this host, whose process is
/// gone, untouched for a minute. Once per folder per process; returns how
/// many it removed.
int remove_stale_temp_files(const std::string& folder);

/// Registers a temporary file for remove_temp_files() for its lifetime. It
/// never fails for want of room: any number of writes at once (--jobs),
/// any path length.
class TempFileRegistration {
public:
    explicit TempFileRegistration(const std::string& path);
    ~TempFileRegistration();
    TempFileRegistration(const TempFileRegistration&) = delete;
    TempFileRegistration& operator=(const TempFileRegistration&) = delete;

    struct Entry; ///< one registered path (temp_files.cpp)

private:
    Entry* m_entry;
};

/// Remove the temporary files of every write in progress. Only
/// async-signal-safe calls: the handler of SIGINT, SIGTERM, SIGHUP and
/// SIGQUIT calls it.
void remove_temp_files();

/// How many temporary files are registered now (for tests).
int registered_temp_files();

} // namespace comicpass
