#!/usr/bin/env bash
# comp_test.sh SCRIPT LINE WORD...: what bash completion offers at the end
# of LINE, whose words (split at '=' as readline splits them) are WORD...
source /usr/share/bash-completion/bash_completion
source "$1"
COMP_LINE=$2
shift 2
COMP_WORDS=("$@"); COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
COMP_POINT=${#COMP_LINE}
COMPREPLY=()
_comicpass comicpass "${COMP_WORDS[COMP_CWORD]}" "${COMP_WORDS[COMP_CWORD-1]}"
printf '%s\n' "${COMPREPLY[@]}"
