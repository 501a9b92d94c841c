// comicpass: a file being written with every failure reported (internal).
// The EXR stream, the PNG and JPEG destinations and the TIFF module's
// IOProxy all write through this, so that a full disk, a quota or an NFS
// server that reports errors only at close fails the write instead of
// leaving a truncated file behind a "wrote" message.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace comicpass {

/// Created exclusively (the path must not exist) and written at a position,
/// through a buffer. Every failure throws std::runtime_error with the
/// operating system's reason ("No space left on device") and is kept, so a
/// caller that had to swallow it (a destructor in OpenEXR) can ask again.
/// finish() makes the file complete or throws: the buffer written, the
/// size on disk equal to the bytes written, the data on the disk (fsync,
/// unless `sync` is false), the descriptor closed.
class OutputFile {
public:
    explicit OutputFile(const std::string& path);
    ~OutputFile(); ///< closes quietly; the caller removes an unfinished file
    OutputFile(const OutputFile&) = delete;
    OutputFile& operator=(const OutputFile&) = delete;

    /// Writes at the current position and moves it on.
    void write(const void* data, size_t bytes);
    void seek(uint64_t position);
    uint64_t tell() const { return m_position; }
    /// The bytes from 0 to the furthest written.
    uint64_t size() const { return m_size; }

    void finish(bool sync);

    /// The first failure, or "".
    const std::string& failure() const { return m_failure; }

private:
    void flush();
    void put(const unsigned char* data, size_t bytes, uint64_t at);
    [[noreturn]] void failed(const std::string& what, int err);

    int m_fd = -1;
    uint64_t m_position = 0, m_size = 0;
    std::vector<unsigned char> m_buffer; ///< bytes from m_buffer_at
    uint64_t m_buffer_at = 0;
    std::string m_failure;
};

/// Where an output named `path` is written: the target of a symbolic link
/// (the link stays a link to the new frame), else the path itself.
std::string final_path(const std::string& path);

/// The folder a path is in: "." for a bare name.
std::string folder_of(const std::string& path);

/// Gives `temp` the permission bits of the file at `path` that it is about
/// to replace, so a 0600 frame stays 0600; nothing when there is none.
void keep_mode_of(const std::string& path, const std::string& temp);

/// Flushes a folder's entries to the disk, so a rename in it survives a
/// crash. Quietly does nothing where a folder cannot be synced.
void sync_folder(const std::string& folder);

} // namespace comicpass
