// comicpass: the one error type of the library.
#pragma once

#include <stdexcept>
#include <string>

#include <OpenImageIO/strutil.h>

namespace comicpass {

/// What went wrong, which also decides the process exit code.
enum class ErrorKind {
    Usage,       ///< bad flag, parameter, look file or name: exit 2
    Input,       ///< unreadable or unsuitable input file: exit 1
    Processing,  ///< a pass failed on valid input: exit 1
    Output,      ///< the output could not be written: exit 1
};

/// Every library failure is reported as an Error. The message names the
/// file (or flag), the problem, and what was expected versus found; only
/// the CLI prints it and turns it into an exit code.
class Error : public std::runtime_error {
public:
    Error(ErrorKind kind, const std::string& message)
        : std::runtime_error(message), m_kind(kind)
    {
    }
    ErrorKind kind() const { return m_kind; }
    /// 2 for usage errors, 1 for everything else.
    int exit_code() const { return m_kind == ErrorKind::Usage ? 2 : 1; }

private:
    ErrorKind m_kind;
};

/// Throw an Error whose message is formatted with {fmt} syntax.
template<typename... Args>
[[noreturn]] void
fail(ErrorKind kind, const char* format, const Args&... args)
{
    throw Error(kind, OIIO::Strutil::fmt::format(format, args...));
}

}  // namespace comicpass
