// comicpass: a file being written with every failure reported.
#include "output/output_file.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace comicpass {

namespace {

// Big enough that OpenEXR's small writes (headers, the offset tables) and
// libpng's are gathered into few system calls; no bigger, since each 4 KB
// of it is a page fault the first time it is written (a 1 MB buffer was
// 256 of the 1080p frame's, docs/PERFORMANCE.md).
constexpr size_t buffer_bytes = size_t(128) << 10;

} // namespace

OutputFile::OutputFile(const std::string& path)
    : m_fd(::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666))
{
    if (m_fd < 0)
        throw std::runtime_error(std::strerror(errno));
    m_buffer.reserve(buffer_bytes);
}

OutputFile::~OutputFile()
{
    if (m_fd >= 0)
        ::close(m_fd);
}

void OutputFile::failed(const std::string& what, int err)
{
    if (m_failure.empty())
        m_failure = std::string(std::strerror(err)) + " (" + what + ")";
    throw std::runtime_error(m_failure);
}

void OutputFile::put(const unsigned char* data, size_t bytes, uint64_t at)
{
    while (bytes > 0) {
        const ssize_t n = ::pwrite(m_fd, data, bytes, off_t(at));
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0)
            failed("writing " + std::to_string(bytes) + " bytes at byte " +
                       std::to_string(at),
                   errno);
        if (n == 0) // a write that makes no progress is a full device
            failed("writing at byte " + std::to_string(at), ENOSPC);
        data += n;
        bytes -= size_t(n);
        at += uint64_t(n);
    }
}

void OutputFile::flush()
{
    if (m_buffer.empty())
        return;
    // Emptied even when the write fails, so a failed flush is not retried
    // by a later one; its memory is kept for the next (a new buffer each
    // time would be a fresh megabyte of pages to fault in).
    struct Empty {
        std::vector<unsigned char>& buffer;
        ~Empty() { buffer.clear(); }
    } empty{m_buffer};
    put(m_buffer.data(), m_buffer.size(), m_buffer_at);
}

void OutputFile::write(const void* data, size_t bytes)
{
    if (!m_failure.empty())
        throw std::runtime_error(m_failure);
    const auto* p = static_cast<const unsigned char*>(data);
    const bool follows = m_position == m_buffer_at + m_buffer.size();
    if (!follows || m_buffer.size() + bytes > buffer_bytes) {
        flush();
        m_buffer_at = m_position;
    }
    if (bytes >= buffer_bytes)
        put(p, bytes, m_position);
    else
        m_buffer.insert(m_buffer.end(), p, p + bytes);
    m_position += bytes;
    m_size = std::max(m_size, m_position);
}

void OutputFile::seek(uint64_t position) { m_position = position; }

void OutputFile::finish(bool sync)
{
    if (!m_failure.empty())
        throw std::runtime_error(m_failure);
    flush();
    if (sync && ::fsync(m_fd) != 0)
        failed("flushing the file to the disk", errno);
    struct stat st {};
    if (::fstat(m_fd, &st) != 0)
        failed("reading the file's size", errno);
    if (uint64_t(st.st_size) != m_size) {
        if (m_failure.empty())
            m_failure = "the file holds " + std::to_string(st.st_size) +
                        " bytes of the " + std::to_string(m_size) + " written";
        throw std::runtime_error(m_failure);
    }
    const int fd = m_fd;
    m_fd = -1;
    if (::close(fd) != 0)
        failed("closing the file", errno);
}

std::string final_path(const std::string& path)
{
    std::error_code ec;
    if (!std::filesystem::is_symlink(path, ec))
        return path;
    const std::filesystem::path target =
        std::filesystem::weakly_canonical(path, ec);
    return ec ? path : target.string();
}

std::string folder_of(const std::string& path)
{
    const std::string folder =
        std::filesystem::path(path).parent_path().string();
    return folder.empty() ? "." : folder;
}

void keep_mode_of(const std::string& path, const std::string& temp)
{
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode))
        ::chmod(temp.c_str(), st.st_mode & 07777);
}

void sync_folder(const std::string& folder)
{
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return;
    ::fsync(fd);
    ::close(fd);
}

} // namespace comicpass
