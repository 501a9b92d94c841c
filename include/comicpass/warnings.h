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
/// sequence reports the same fallback on every frame, so a message is kept
/// with the first source that reported it and counted for the others.
class WarningList final : public WarningSink {
public:
    /// `on_first`, when set, is called with each warning the first time its
    /// message is reported, as "source: message" (the CLI prints it then).
    explicit WarningList(std::function<void(const std::string&)> on_first = {})
        : m_on_first(std::move(on_first))
    {
    }
    void warn(const std::string& source,
              const std::string& message) const override;
    /// "source: message", each message once, with its first source.
    std::vector<std::string> messages() const;

    /// A message reported by more than one source (the frames of a
    /// sequence): the message and how many sources reported it.
    struct Repeated {
        std::string message;
        size_t sources;
    };
    std::vector<Repeated> repeated() const;

private:
    struct Kept {
        std::string line, message;
        std::vector<std::string> sources;
    };
    std::function<void(const std::string&)> m_on_first;
    mutable std::mutex m_mutex;
    mutable std::vector<Kept> m_kept;
};

} // namespace comicpass
