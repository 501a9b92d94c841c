// comicpass: an input file's bytes, opened once (internal). Every reader of
// the file (the header guards, OpenEXR Core, the C++ library's decoders)
// reads through the one ByteSource, so a file replaced on disk while it is
// open (a farm writing the next version) is never read in two versions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace comicpass {

class ByteSource {
public:
    /// The file at `path`, opened for reading. Throws an input Error
    /// naming it when it is missing, a folder or unreadable.
    static std::shared_ptr<const ByteSource> open_file(const std::string& path);
    /// Bytes in memory (stdin, a converted image); `name` names them in
    /// messages.
    static std::shared_ptr<const ByteSource>
    from_bytes(std::string name, std::vector<unsigned char> bytes);
    /// An EXR read from the stream `fd` (standard input) to its end,
    /// checked as it arrives: the magic number in its first bytes, then
    /// the header, whose windows must be within `max_pixels` and whose
    /// parts bound how much more is read (exr/guards.h). Throws an input
    /// Error naming `name` at the first thing wrong.
    static std::shared_ptr<const ByteSource>
    read_stream(std::string name, int fd, size_t max_pixels);

    ~ByteSource();
    ByteSource(const ByteSource&) = delete;
    ByteSource& operator=(const ByteSource&) = delete;

    const std::string& name() const { return m_name; }
    /// The size when opened.
    uint64_t size() const { return m_size; }
    /// Copy up to `count` bytes at `offset` into `dst`; returns how many
    /// there were (fewer past the end). Safe from any thread.
    size_t read(uint64_t offset, size_t count, void* dst) const;

private:
    ByteSource() = default;
    std::string m_name;
    int m_fd = -1;
    /// In-memory input, in blocks of block_bytes (one block for
    /// from_bytes): a stream is kept as it was read, never copied whole.
    std::vector<std::vector<unsigned char>> m_blocks;
    size_t m_block_bytes = 0;
    uint64_t m_size = 0;
};

} // namespace comicpass
