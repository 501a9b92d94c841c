// comicpass: the one error type of the library.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace comicpass {

/// What went wrong, which also decides the process exit code.
enum class ErrorKind {
    Usage,      ///< bad flag, parameter, look file or name: exit 2
    Input,      ///< unreadable or unsuitable input file: exit 1
    Processing, ///< a pass failed on valid input: exit 1
    Output,     ///< the output could not be written: exit 1
};

/// The run setting an error is about, in the library's own terms: key
/// "passes", "renderer", "aov", "output" ..., and the value given. Only
/// the CLI knows which flag carried it.
struct Setting {
    std::string key;
    std::string value;
    bool empty() const { return key.empty(); }
};

/// Every library failure is reported as an Error. The message names the
/// file (or setting), the problem, and what was expected versus found;
/// only the CLI prints it and turns it into an exit code.
class Error : public std::runtime_error {
public:
    Error(ErrorKind kind, const std::string& message, Setting setting = {})
        : std::runtime_error(message), m_kind(kind),
          m_setting(std::move(setting))
    {
    }
    ErrorKind kind() const { return m_kind; }
    /// 2 for usage errors, 1 for everything else.
    int exit_code() const { return m_kind == ErrorKind::Usage ? 2 : 1; }
    /// The setting the error is about, if any; what() does not repeat it.
    const Setting& setting() const { return m_setting; }

private:
    ErrorKind m_kind;
    Setting m_setting;
};

/// Throw an Error whose message is formatted with {fmt} syntax.
template <typename... Args>
[[noreturn]] void fail(ErrorKind kind, const char* format, const Args&... args)
{
    throw Error(kind, fmt::format(format, args...));
}

/// The same, about a setting (see Setting).
template <typename... Args>
[[noreturn]] void fail_setting(ErrorKind kind, Setting setting,
                               const char* format, const Args&... args)
{
    throw Error(kind, fmt::format(format, args...), std::move(setting));
}

} // namespace comicpass
