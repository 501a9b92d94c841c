// comicpass: the few string operations messages and parsing need (ASCII
// case-insensitive comparisons, split, strip, join, replace), so the core
// needs no string library of its own.
#pragma once

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

namespace comicpass::text {

inline char lower_char(char c)
{
    return char(std::tolower(static_cast<unsigned char>(c)));
}

inline std::string lower(std::string_view s)
{
    std::string out(s);
    for (char& c : out)
        c = lower_char(c);
    return out;
}

inline std::string upper(std::string_view s)
{
    std::string out(s);
    for (char& c : out)
        c = char(std::toupper(static_cast<unsigned char>(c)));
    return out;
}

inline bool iequals(std::string_view a, std::string_view b)
{
    return a.size() == b.size() &&
           std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return lower_char(x) == lower_char(y);
           });
}

inline bool istarts_with(std::string_view s, std::string_view prefix)
{
    return s.size() >= prefix.size() &&
           iequals(s.substr(0, prefix.size()), prefix);
}

inline bool iends_with(std::string_view s, std::string_view suffix)
{
    return s.size() >= suffix.size() &&
           iequals(s.substr(s.size() - suffix.size()), suffix);
}

/// The first `most` characters of `s`, and "..." when it is longer.
inline std::string ellipsis(std::string_view s, size_t most)
{
    return s.size() <= most ? std::string(s)
                            : std::string(s.substr(0, most)) + "...";
}

inline bool icontains(std::string_view s, std::string_view part)
{
    return std::search(s.begin(), s.end(), part.begin(), part.end(),
                       [](char x, char y) {
                           return lower_char(x) == lower_char(y);
                       }) != s.end();
}

/// A string from a file fit for a one-line message: printable ASCII,
/// clipped to 40 characters.
inline std::string printable(std::string_view s)
{
    std::string out;
    for (char c : s.substr(0, 40))
        out += (c >= 32 && c < 127) ? c : '?';
    return s.size() > 40 ? out + "..." : out;
}

/// `s` without leading and trailing white space.
inline std::string strip(std::string_view s)
{
    const char* space = " \t\n\r\f\v";
    const size_t b = s.find_first_not_of(space);
    if (b == std::string_view::npos)
        return {};
    return std::string(s.substr(b, s.find_last_not_of(space) - b + 1));
}

/// The pieces of `s` between the separators, as Python's str.split(sep):
/// "" gives one empty piece, "a,,b" an empty one between.
inline std::vector<std::string> splits(std::string_view s, std::string_view sep)
{
    std::vector<std::string> out;
    size_t from = 0;
    for (size_t at; (at = s.find(sep, from)) != std::string_view::npos;
         from = at + sep.size())
        out.emplace_back(s.substr(from, at - from));
    out.emplace_back(s.substr(from));
    return out;
}

/// `s` with every `pattern` replaced by `replacement`.
inline std::string replace(std::string_view s, std::string_view pattern,
                           std::string_view replacement)
{
    std::string out;
    size_t from = 0;
    for (size_t at; !pattern.empty() &&
                    (at = s.find(pattern, from)) != std::string_view::npos;
         from = at + pattern.size()) {
        out.append(s.substr(from, at - from));
        out.append(replacement);
    }
    out.append(s.substr(from));
    return out;
}

/// The items of `items` (anything fmt formats) with `sep` between them.
template <class Items>
std::string join(const Items& items, std::string_view sep)
{
    std::string out;
    bool first = true;
    for (const auto& item : items) {
        if (!first)
            out.append(sep);
        first = false;
        fmt::format_to(std::back_inserter(out), "{}", item);
    }
    return out;
}

/// The candidate nearest `key` by edit distance, if near enough to be a
/// slip of the keyboard; "" otherwise.
inline std::string closest(const std::string& key,
                           const std::vector<std::string>& candidates)
{
    auto distance = [](const std::string& a, const std::string& b) {
        std::vector<size_t> row(b.size() + 1);
        for (size_t j = 0; j <= b.size(); ++j)
            row[j] = j;
        for (size_t i = 1; i <= a.size(); ++i) {
            size_t diag = row[0];
            row[0] = i;
            for (size_t j = 1; j <= b.size(); ++j) {
                size_t up = row[j];
                row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                                   diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
                diag = up;
            }
        }
        return row[b.size()];
    };
    std::string best;
    size_t best_d = std::max<size_t>(3, key.size() / 3) + 1;
    for (const std::string& c : candidates) {
        size_t d = distance(key, c);
        if (d < best_d) {
            best_d = d;
            best = c;
        }
    }
    return best;
}

/// " (did you mean 'x'?)" for the nearest candidate, or "".
inline std::string did_you_mean(const std::string& key,
                                const std::vector<std::string>& candidates)
{
    const std::string near = closest(key, candidates);
    return near.empty() ? "" : " (did you mean '" + near + "'?)";
}

} // namespace comicpass::text
