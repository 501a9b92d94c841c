// comicpass: an input file's bytes, opened once.
#include "exr/byte_source.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <comicpass/error.h>

namespace comicpass {

std::shared_ptr<const ByteSource> ByteSource::open_file(const std::string& path)
{
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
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
    source->m_size = S_ISREG(st.st_mode) ? uint64_t(st.st_size) : 0;
    return source;
}

std::shared_ptr<const ByteSource>
ByteSource::from_bytes(std::string name, std::vector<unsigned char> bytes)
{
    std::shared_ptr<ByteSource> source(new ByteSource);
    source->m_name = std::move(name);
    source->m_size = bytes.size();
    source->m_bytes = std::move(bytes);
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
        std::memcpy(dst, m_bytes.data() + offset, count);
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
