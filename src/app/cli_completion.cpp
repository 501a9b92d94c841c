// comicpass: bash and zsh completion, generated from the option table, the
// parameter table, the passes, the renderer presets and the built-in
// looks, so a new option or parameter completes without an edit here.
#include "app/cli_completion.h"

#include <fmt/format.h>

#include <comicpass/error.h>
#include <comicpass/params.h>

#include "app/cli_options.h"
#include "gbuffer/renderer_presets.h"
#include "passes/pass.h"
#include "util/text.h"

namespace comicpass {

namespace {

std::vector<std::string> split_flags(const std::string& flags)
{
    return text::splits(flags, ",");
}

// What an option's value completes to: files (and for --look the
// built-in names too), a closed set of words, or nothing (free text).
struct ValueWords {
    enum Kind { None, Files, Words } kind = None;
    std::vector<std::string> words;
};

ValueWords value_words(const OptionDef& def)
{
    ValueWords v;
    if (!def.choices.empty()) {
        v.kind = ValueWords::Words;
        v.words = def.choices;
    } else if (def.value == "FILE" || def.value == "NAME|FILE") {
        v.kind = ValueWords::Files;
    } else if (def.flags == "--renderer") {
        v.kind = ValueWords::Words;
        for (const RendererPreset& p : renderer_presets())
            v.words.push_back(p.name);
    } else if (def.flags == "--passes") {
        v.kind = ValueWords::Words;
        for (const PassInfo& p : pass_registry())
            v.words.push_back(p.name);
    }
    if (def.flags == "--look") // a built-in name, or a file
        v.words = builtin_look_names();
    return v;
}

// The values of KEY=VALUE a parameter may take: its choices, true/false.
std::vector<std::string> param_values(const ParamDef& d)
{
    if (d.type == ParamType::Choice)
        return d.choices;
    if (d.type == ParamType::Bool)
        return {"true", "false"};
    return {};
}

std::string bash_script()
{
    std::string option_words, value_cases, param_cases, keys;
    for (const OptionDef& def : option_table()) {
        if (def.flags.empty() || def.hidden)
            continue;
        const std::vector<std::string> flags = split_flags(def.flags);
        option_words += " " + text::join(flags, " ");
        if (def.value.empty())
            continue;
        const ValueWords v = value_words(def);
        const std::string pattern = text::join(flags, "|");
        if (def.flags == "--set" || def.flags == "--set-for")
            continue; // KEY=VALUE below
        if (v.kind == ValueWords::Files)
            value_cases +=
                fmt::format("    {}) COMPREPLY=($(compgen -W '{}' -- \"$cur\") "
                            "$(compgen -f -- \"$cur\")); return ;;\n",
                            pattern, text::join(v.words, " "));
        else if (v.kind == ValueWords::Words)
            value_cases +=
                fmt::format("    {}) COMPREPLY=($(compgen -W '{}' -- "
                            "\"$cur\")); return ;;\n",
                            pattern, text::join(v.words, " "));
        else
            value_cases += fmt::format("    {}) return ;;\n", pattern);
    }
    for (const ParamDef& d : all_param_defs()) {
        keys += " " + d.key + "=";
        const std::vector<std::string> values = param_values(d);
        if (!values.empty())
            param_cases += fmt::format("      {}) words='{}' ;;\n", d.key,
                                       text::join(values, " "));
        else if (d.type == ParamType::Path)
            param_cases += fmt::format("      {}) files=1 ;;\n", d.key);
    }
    return fmt::format(
        R"SH(# bash completion for comicpass (generated: comicpass --print-completion bash)
_comicpass() {{
  local cur prev words cword
  if declare -F _init_completion >/dev/null; then
    _init_completion -n = || return
  else
    cur=${{COMP_WORDS[COMP_CWORD]}}
    prev=${{COMP_WORDS[COMP_CWORD-1]}}
  fi
  case $prev in
    --set|--set-for)
      if [[ $cur == *=* ]]; then
        local key=${{cur%%=*}} value=${{cur#*=}} words='' files=0
        # Readline replaces the text after the last '=' when '=' breaks
        # words (its default): then the value alone.
        local prefix=$key=
        [[ ${{COMP_WORDBREAKS-=}} == *=* ]] && prefix=
        case $key in
{}        esac
        if [ "$files" = 1 ]; then
          COMPREPLY=($(compgen -f -P "$prefix" -- "$value"))
        else
          COMPREPLY=($(compgen -W "$words" -P "$prefix" -- "$value"))
        fi
      else
        COMPREPLY=($(compgen -W '{}' -- "$cur"))
        compopt -o nospace 2>/dev/null
      fi
      return ;;
{}  esac
  if [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W '{}' -- "$cur"))
    return
  fi
  COMPREPLY=($(compgen -f -X '!*.@(exr|EXR)' -- "$cur") $(compgen -d -- "$cur"))
}}
complete -o filenames -F _comicpass comicpass
)SH",
        param_cases, text::strip(keys), value_cases, text::strip(option_words));
}

// A zsh description: no brackets or colons, which _arguments reads.
std::string zsh_doc(std::string doc)
{
    if (const size_t dot = doc.find(". "); dot != std::string::npos)
        doc.resize(dot);
    for (char& c : doc)
        if (c == '[' || c == ']' || c == ':' || c == '\'' || c == '`')
            c = c == '[' ? '(' : c == ']' ? ')' : c == ':' ? ',' : ' ';
    return doc;
}

std::string zsh_script()
{
    std::string specs, key_cases, keys;
    for (const OptionDef& def : option_table()) {
        if (def.flags.empty() || def.hidden)
            continue;
        const std::vector<std::string> flags = split_flags(def.flags);
        const std::string doc = zsh_doc(def.doc);
        std::string action;
        if (!def.value.empty()) {
            const ValueWords v = value_words(def);
            if (def.flags == "--set" || def.flags == "--set-for")
                action = ":KEY=VALUE:->param";
            else if (v.kind == ValueWords::Files && v.words.empty())
                action = fmt::format(":{}:_files", def.value);
            else if (v.kind == ValueWords::Files)
                action = fmt::format(":{}:_alternative 'looks:look:({})' "
                                     "'files:file:_files'",
                                     def.value, text::join(v.words, " "));
            else if (v.kind == ValueWords::Words)
                action = fmt::format(":{}:({})", def.value,
                                     text::join(v.words, " "));
            else
                action = fmt::format(":{}: ", def.value);
        }
        const std::string repeat =
            def.values != 1 || def.flags == "--set" || def.flags == "--look" ||
                    def.flags == "--aov" || def.flags == "--colorspace"
                ? "*"
                : "";
        for (const std::string& flag : flags)
            specs +=
                fmt::format("    '{}{}[{}]{}' \\\n", repeat, flag, doc, action);
    }
    for (const ParamDef& d : all_param_defs()) {
        keys += " " + d.key;
        const std::vector<std::string> values = param_values(d);
        if (!values.empty())
            key_cases +=
                fmt::format("        {}) compadd -P \"$key=\" -- {} ;;\n",
                            d.key, text::join(values, " "));
        else if (d.type == ParamType::Path)
            key_cases +=
                fmt::format("        {}) compset -P '*='; _files ;;\n", d.key);
    }
    return fmt::format(
        R"SH(#compdef comicpass
# zsh completion for comicpass (generated: comicpass --print-completion zsh)
_comicpass() {{
  local curcontext=$curcontext state line
  typeset -A opt_args
  _arguments -s -S \
{}    '1:input EXR:_files -g "*.(exr|EXR)"' && return
  case $state in
    param)
      if [[ $PREFIX == *=* ]]; then
        local key=${{PREFIX%%=*}}
        case $key in
{}        esac
      else
        compadd -S = -- {}
      fi ;;
  esac
}}
_comicpass "$@"
)SH",
        specs, key_cases, text::strip(keys));
}

} // namespace

std::string completion_script(const std::string& shell)
{
    if (shell == "bash")
        return bash_script();
    if (shell == "zsh")
        return zsh_script();
    fail_setting(ErrorKind::Usage, {"print_completion", shell},
                 "no completion for the shell '{}'; expected bash or zsh",
                 shell);
}

} // namespace comicpass
