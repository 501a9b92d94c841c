// comicpass: the warning channel. The library never prints: every
// substitution it makes that the user did not ask for (a fallback to
// Phong light, to screen-space patterns, to a plain ink colour) is
// reported to a sink, and the caller decides what to show.
#pragma once

#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace comicpass {

class WarningSink {
public:
    virtual ~WarningSink() = default;
    /// `source`: the file concerned; `message`: what was substituted, why,
    /// and how to choose otherwise. Called from any thread.
    virtual void warn(const std::string& source,
                      const std::string& message) const = 0;
};

/// Keeps each distinct warning once, in the order first reported: a
/// sequence reports the same fallback on every frame.
class WarningList final : public WarningSink {
public:
    /// `on_first`, when set, is called with each warning the first time it
    /// is reported (the CLI prints it then).
    explicit WarningList(std::function<void(const std::string&)> on_first = {})
        : m_on_first(std::move(on_first))
    {
    }
    void warn(const std::string& source,
              const std::string& message) const override;
    /// "source: message", each once.
    std::vector<std::string> messages() const;

private:
    std::function<void(const std::string&)> m_on_first;
    mutable std::mutex m_mutex;
    mutable std::vector<std::string> m_messages;
};

} // namespace comicpass
