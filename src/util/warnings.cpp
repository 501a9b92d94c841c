// comicpass: the warning channel.
#include <comicpass/warnings.h>

#include <algorithm>

namespace comicpass {

void WarningList::warn(const std::string& source,
                       const std::string& message) const
{
    std::lock_guard<std::mutex> lock(m_mutex);
    const auto kept =
        std::find_if(m_kept.begin(), m_kept.end(),
                     [&](const Kept& k) { return k.message == message; });
    if (kept != m_kept.end()) {
        if (std::find(kept->sources.begin(), kept->sources.end(), source) ==
            kept->sources.end())
            kept->sources.push_back(source);
        return;
    }
    std::string line = source.empty() ? message : source + ": " + message;
    if (m_on_first)
        m_on_first(line);
    m_kept.push_back({std::move(line), message, {source}});
}

std::vector<std::string> WarningList::messages() const
{
    std::lock_guard<std::mutex> lock(m_mutex);
    std::vector<std::string> lines;
    for (const Kept& k : m_kept)
        lines.push_back(k.line);
    return lines;
}

std::vector<WarningList::Repeated> WarningList::repeated() const
{
    std::lock_guard<std::mutex> lock(m_mutex);
    std::vector<Repeated> out;
    for (const Kept& k : m_kept)
        if (k.sources.size() > 1)
            out.push_back({k.message, k.sources.size()});
    return out;
}

} // namespace comicpass
