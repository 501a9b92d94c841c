// comicpass: how deep a TOML text nests, read from the text.
#include "params/toml_nesting.h"

#include <string>
#include <vector>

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
        if (depth > m_deepest.depth)
            m_deepest = {depth, m_line};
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

} // namespace comicpass
