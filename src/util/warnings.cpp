// comicpass: the warning channel.
#include <comicpass/warnings.h>

#include <algorithm>

namespace comicpass {

void WarningList::warn(const std::string& source,
                       const std::string& message) const
{
    std::string line = source.empty() ? message : source + ": " + message;
    std::lock_guard<std::mutex> lock(m_mutex);
    if (std::find(m_messages.begin(), m_messages.end(), line) !=
        m_messages.end())
        return;
    if (m_on_first)
        m_on_first(line);
    m_messages.push_back(std::move(line));
}

std::vector<std::string> WarningList::messages() const
{
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_messages;
}

} // namespace comicpass
