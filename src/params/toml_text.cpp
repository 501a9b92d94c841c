// comicpass: a TOML text read before toml++ parses it.
#include "params/toml_text.h"

#include <string>
#include <vector>

#include <fmt/format.h>

#include <comicpass/error.h>

namespace comicpass {

namespace {

class NestingScan {
public:
    explicit NestingScan(std::string_view text) : m_text(text) {}

    TomlNesting deepest()
    {
        while (m_at < m_text.size()) {
            const char c = m_text[m_at];
            if (c == '\n') {
                ++m_line;
                m_line_start = true;
                if (m_open.empty())
                    start_key();
                ++m_at;
            } else if (c == '#') {
                while (m_at < m_text.size() && m_text[m_at] != '\n')
                    ++m_at;
            } else if (c == '"' || c == '\'') {
                skip_string();
                m_line_start = false;
            } else if (c == '[' && m_line_start && m_open.empty()) {
                header();
            } else {
                structure(c);
                m_line_start = m_line_start && (c == ' ' || c == '\t');
                ++m_at;
            }
        }
        return m_deepest;
    }

private:
    struct Open {
        int depth;
        bool table; // an inline table; else an array
    };

    int container() const
    {
        return m_open.empty() ? m_base : m_open.back().depth;
    }
    void note(int depth)
    {
        if (depth > m_deepest.depth) {
            m_deepest.depth = depth;
            m_deepest.line = m_line;
        }
    }
    void start_key()
    {
        m_in_key = true;
        m_key_segments = 1;
    }

    // [a.b.c] or [[a.b]]: the tables that follow are this deep.
    void header()
    {
        ++m_at;
        int segments = 1;
        if (m_at < m_text.size() && m_text[m_at] == '[') {
            ++segments; // the array of tables
            ++m_at;
        }
        while (m_at < m_text.size() && m_text[m_at] != ']' &&
               m_text[m_at] != '\n') {
            if (m_text[m_at] == '"' || m_text[m_at] == '\'')
                skip_string();
            else
                segments += m_text[m_at++] == '.';
        }
        m_base = segments;
        note(m_base);
        m_line_start = false;
    }

    // A key's dots add tables; a value's brackets open arrays and tables.
    void structure(char c)
    {
        if (m_in_key) {
            if (c == '.')
                ++m_key_segments;
            else if (c == '=') {
                m_value_depth = container() + m_key_segments;
                note(m_value_depth);
                m_in_key = false;
            } else if (c == '}' && !m_open.empty())
                close(); // {}
            return;
        }
        if (c == '{' || c == '[') {
            const bool table = c == '{';
            const int depth = m_open.empty() || m_open.back().table
                                  ? m_value_depth
                                  : m_open.back().depth + 1;
            m_open.push_back({depth, table});
            note(depth + (table ? 0 : 1));
            if (table)
                start_key();
        } else if (c == '}' || c == ']') {
            if (!m_open.empty())
                close();
        } else if (c == ',' && !m_open.empty() && m_open.back().table) {
            start_key();
        }
    }

    void close()
    {
        m_open.pop_back();
        m_in_key = false;
    }

    // Any of TOML's four strings, with the lines it spans.
    void skip_string()
    {
        const char quote = m_text[m_at];
        const bool triple = m_text.substr(m_at, 3) == std::string(3, quote);
        m_at += triple ? 3 : 1;
        while (m_at < m_text.size()) {
            const char c = m_text[m_at];
            if (c == '\\' && quote == '"') {
                m_at += 2;
                continue;
            }
            if (c == '\n') {
                if (!triple)
                    return;
                ++m_line;
            }
            if (c == quote &&
                (!triple || m_text.substr(m_at, 3) == std::string(3, quote))) {
                m_at += triple ? 3 : 1;
                return;
            }
            ++m_at;
        }
    }

    std::string_view m_text;
    size_t m_at = 0;
    int m_line = 1;
    bool m_line_start = true;
    int m_base = 0; // the depth of the [table] the keys are in
    bool m_in_key = true;
    int m_key_segments = 1, m_value_depth = 0;
    std::vector<Open> m_open; // inline tables and arrays
    TomlNesting m_deepest;
};

} // namespace

TomlNesting toml_nesting(std::string_view text)
{
    return NestingScan(text).deepest();
}

namespace {

// The document rewritten a character at a time, string by string.
class AsciiRewrite {
public:
    AsciiRewrite(std::string_view text, const std::string& file)
        : m_text(text), m_file(file)
    {
        m_out.reserve(text.size());
    }

    std::string run()
    {
        while (m_at < m_text.size()) {
            const char c = m_text[m_at];
            if (c == '#')
                comment();
            else if (c == '"' || c == '\'')
                string(c);
            else if (static_cast<unsigned char>(c) >= 0x80)
                fail(ErrorKind::Usage,
                     "{}:{}: a character that is not ASCII outside a string "
                     "or comment; expected keys of ASCII letters, digits, "
                     "'-' and '_' (quote any other key: \"name\" = 1)",
                     m_file, m_line);
            else
                copy();
        }
        return std::move(m_out);
    }

private:
    void copy()
    {
        m_line += m_text[m_at] == '\n';
        m_out += m_text[m_at++];
    }

    // The code point at m_at, moved past; a usage Error if not UTF-8.
    char32_t code_point()
    {
        const auto byte = [&](size_t i) {
            return i < m_text.size() ? static_cast<unsigned char>(m_text[i])
                                     : 0u;
        };
        const unsigned lead = byte(m_at);
        const int extra = lead >= 0xF0 ? 3 : lead >= 0xE0 ? 2 : 1;
        char32_t cp = lead & (0x3F >> extra);
        for (int i = 1; i <= extra; ++i) {
            const unsigned next = byte(m_at + size_t(i));
            if ((next & 0xC0) != 0x80 || lead < 0xC2 || lead > 0xF4)
                fail(ErrorKind::Usage,
                     "{}:{}: bytes that are not UTF-8; expected a look file "
                     "in UTF-8",
                     m_file, m_line);
            cp = (cp << 6) | (next & 0x3F);
        }
        m_at += size_t(extra) + 1;
        return cp;
    }

    void comment()
    {
        while (m_at < m_text.size() && m_text[m_at] != '\n') {
            if (static_cast<unsigned char>(m_text[m_at]) >= 0x80) {
                code_point();
                m_out += '?';
            } else {
                copy();
            }
        }
    }

    // How many `quote`s in a row start at m_at.
    size_t run_of(char quote) const
    {
        size_t n = 0;
        while (m_at + n < m_text.size() && m_text[m_at + n] == quote)
            ++n;
        return n;
    }

    // A basic or literal string, one line or several, written as a basic
    // string of the same value.
    void string(char quote)
    {
        const bool literal = quote == '\'';
        const size_t opening = run_of(quote);
        if (opening == 2) { // an empty string
            m_out += "\"\"";
            m_at += 2;
            return;
        }
        const bool triple = opening >= 3;
        m_at += triple ? 3 : 1;
        m_out += triple ? "\"\"\"" : "\"";
        while (m_at < m_text.size()) {
            const char c = m_text[m_at];
            if (c == quote) {
                const size_t n = triple ? run_of(quote) : 1;
                if (!triple || n >= 3) {
                    // Up to two quotes just inside the closing ones are
                    // the string's own.
                    for (size_t i = 3; i < n; ++i)
                        m_out += literal ? "'" : "\\\"";
                    m_at += triple ? n : 1;
                    m_out += triple ? "\"\"\"" : "\"";
                    return;
                }
                for (size_t i = 0; i < n; ++i, ++m_at)
                    m_out += literal ? "'" : "\\\"";
                continue;
            }
            if (c == '\n' && !triple)
                return; // unterminated: toml++ says so
            if (static_cast<unsigned char>(c) >= 0x80) {
                const char32_t cp = code_point();
                m_out += cp > 0xFFFF ? fmt::format("\\U{:08X}", uint32_t(cp))
                                     : fmt::format("\\u{:04X}", uint32_t(cp));
            } else if (literal && (c == '\\' || c == '"')) {
                m_out += '\\';
                m_out += m_text[m_at++];
            } else if (!literal && c == '\\' && m_at + 1 < m_text.size() &&
                       static_cast<unsigned char>(m_text[m_at + 1]) < 0x80 &&
                       m_text[m_at + 1] != '\n') {
                copy(); // an escape, and the character it escapes
                copy();
            } else {
                copy();
            }
        }
    }

    std::string_view m_text;
    const std::string& m_file;
    size_t m_at = 0;
    int m_line = 1;
    std::string m_out;
};

} // namespace

std::string toml_ascii(std::string_view text, const std::string& file)
{
    return AsciiRewrite(text, file).run();
}

} // namespace comicpass
