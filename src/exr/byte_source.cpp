// comicpass: an input file's bytes, opened once.
#include "exr/byte_source.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <comicpass/error.h>

#include "exr/guards.h"
#include "util/files.h"

namespace comicpass {

std::shared_ptr<const ByteSource> ByteSource::open_file(const std::string& path)
{
    // Non-blocking, so a FIFO is refused instead of waited on.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int err = errno;
        if (err == ENOENT)
            fail(ErrorKind::Input, "{}: no such file", path);
        fail(ErrorKind::Input, "{}: cannot be opened for reading: {}", path,
             std::strerror(err));
    }
    std::shared_ptr<ByteSource> source(new ByteSource);
    source->m_name = path;
    source->m_fd = fd;
    struct stat st {};
    if (::fstat(fd, &st) != 0)
        fail(ErrorKind::Input, "{}: cannot be read: {}", path,
             std::strerror(errno));
    if (S_ISDIR(st.st_mode))
        fail(ErrorKind::Input,
             "{}: is a directory; expected an OpenEXR file (for a frame "
             "sequence give a pattern such as render.####.exr)",
             path);
    if (!S_ISREG(st.st_mode))
        fail(ErrorKind::Input,
             "{}: is {}; expected a regular OpenEXR file (give - to read "
             "standard input)",
             path, file_kind(st.st_mode));
    source->m_size = uint64_t(st.st_size);
    return source;
}

std::shared_ptr<const ByteSource>
ByteSource::from_bytes(std::string name, std::vector<unsigned char> bytes)
{
    std::shared_ptr<ByteSource> source(new ByteSource);
    source->m_name = std::move(name);
    source->m_size = bytes.size();
    source->m_block_bytes = std::max<size_t>(bytes.size(), 1);
    source->m_blocks.push_back(std::move(bytes));
    return source;
}

std::shared_ptr<const ByteSource>
ByteSource::read_stream(std::string name, int fd, size_t max_pixels)
{
    constexpr size_t block = size_t(4) << 20;
    // Past this, a header still incomplete is not an EXR's.
    constexpr uint64_t max_header = uint64_t(256) << 20;
    std::shared_ptr<ByteSource> source(new ByteSource);
    source->m_name = std::move(name);
    source->m_block_bytes = block;
    std::vector<unsigned char> head; // the first block, until the bound
    uint64_t bound = 0, size = 0;
    size_t tried = 4; // bytes of the head when the bound was last tried
    for (;;) {
        std::vector<unsigned char>& into =
            bound == 0 ? head : source->m_blocks.back();
        if (bound == 0 && into.size() == into.capacity())
            into.reserve(std::max<size_t>(2 * into.size(), 65536));
        if (bound != 0 && into.size() == block) {
            source->m_blocks.emplace_back();
            source->m_blocks.back().reserve(block);
            continue;
        }
        const size_t room =
            bound == 0 ? into.capacity() - into.size() : block - into.size();
        const size_t at = into.size();
        into.resize(at + room);
        const ssize_t n = ::read(fd, into.data() + at, room);
        const int err = errno;
        into.resize(at + size_t(std::max<ssize_t>(n, 0)));
        if (n < 0 && err == EINTR)
            continue;
        if (n < 0)
            fail(ErrorKind::Input, "{}: cannot be read: {}", source->m_name,
                 std::strerror(err));
        size += uint64_t(std::max<ssize_t>(n, 0));
        if (bound == 0) {
            if (head.empty() && n == 0)
                fail(
                    ErrorKind::Input,
                    "{}: standard input is empty; expected an OpenEXR G-buffer",
                    source->m_name);
            if (head.size() >= 4 || n == 0)
                check_magic(source->m_name, head.data(), head.size());
            // Each try walks the header from its start: tried again only
            // once the bytes have doubled, so a header of many attributes
            // arriving slowly costs twice its walk, not its walk per read.
            if (head.size() >= 2 * tried || n == 0) {
                bound = stream_size_bound(source->m_name, head.data(),
                                          head.size(), max_pixels);
                tried = head.size();
            }
            if (bound == 0 && head.size() > max_header)
                fail(ErrorKind::Input,
                     "{}: no complete EXR header in the first {} MB; "
                     "expected a header of at most that",
                     source->m_name, max_header >> 20);
            if (bound != 0 || n == 0) {
                // From here on, blocks of a fixed size: the head, then
                // more, each read into place.
                for (size_t at = 0; at < head.size(); at += block)
                    source->m_blocks.emplace_back(
                        head.begin() + long(at),
                        head.begin() + long(std::min(head.size(), at + block)));
                if (source->m_blocks.empty())
                    source->m_blocks.emplace_back();
                source->m_blocks.back().reserve(block);
                head = {};
            }
        }
        if (bound != 0 && size > bound)
            fail(ErrorKind::Input,
                 "{}: more than the {} bytes its EXR header accounts for "
                 "arrived; expected one EXR file on the stream",
                 source->m_name, bound);
        if (n == 0)
            break;
    }
    source->m_size = size;
    return source;
}

ByteSource::~ByteSource()
{
    if (m_fd >= 0)
        ::close(m_fd);
}

size_t ByteSource::read(uint64_t offset, size_t count, void* dst) const
{
    if (offset >= m_size)
        return 0;
    count = size_t(std::min<uint64_t>(count, m_size - offset));
    if (m_fd < 0) {
        auto* out = static_cast<unsigned char*>(dst);
        for (size_t done = 0; done < count;) {
            const uint64_t at = offset + done;
            const std::vector<unsigned char>& b =
                m_blocks[size_t(at / m_block_bytes)];
            const size_t in = size_t(at % m_block_bytes);
            const size_t n = std::min(count - done, b.size() - in);
            std::memcpy(out + done, b.data() + in, n);
            done += n;
        }
        return count;
    }
    size_t done = 0;
    while (done < count) {
        const ssize_t n = ::pread(m_fd, static_cast<char*>(dst) + done,
                                  count - done, off_t(offset + done));
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        done += size_t(n);
    }
    return done;
}

} // namespace comicpass
