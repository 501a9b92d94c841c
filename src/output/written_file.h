// comicpass: the file a C library (libpng, libjpeg) writes a display image
// into (internal).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace comicpass {

/// Created for writing, or a std::runtime_error naming the path and why;
/// close() reports a failed close (a full disk shows there), and a file
/// never closed is closed quietly (the writer removes it).
class WrittenFile {
public:
    explicit WrittenFile(std::string path)
        : m_path(std::move(path)), m_file(std::fopen(m_path.c_str(), "wb"))
    {
        if (!m_file)
            throw std::runtime_error(m_path + ": " + std::strerror(errno));
    }
    ~WrittenFile()
    {
        if (m_file)
            std::fclose(m_file);
    }
    WrittenFile(const WrittenFile&) = delete;
    WrittenFile& operator=(const WrittenFile&) = delete;

    std::FILE* get() const { return m_file; }
    void close()
    {
        std::FILE* file = m_file;
        m_file = nullptr;
        if (std::fclose(file) != 0)
            throw std::runtime_error(m_path + ": " + std::strerror(errno));
    }

private:
    std::string m_path;
    std::FILE* m_file;
};

} // namespace comicpass
