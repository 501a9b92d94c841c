#!/usr/bin/env bash
# Two comicpass binaries on one input, alternated A, B, A, B over N pairs,
# for a change that must not slow anything: medians of wall time and peak
# RSS for EXR and PNG output, and of the -v decode time, with B/A ratios.
#   bench/ab.sh OLD_BINARY NEW_BINARY INPUT.exr [PAIRS]
set -eu
old=$1 new=$2 input=$3 pairs=${4:-7}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
run() { /usr/bin/time -f "%e %M" -o "$work/t" "$@" >/dev/null 2>&1; cat "$work/t"; }
decode() { "$@" -v 2>&1 | awk '$2 == "decode" { print $3; exit }'; }
for ext in exr png; do
  ta=() tb=() ma=() mb=() da=() db=()
  for _ in $(seq 1 "$pairs"); do
    read -r t m < <(run "$old" "$input" -o "$work/a.$ext"); ta+=("$t"); ma+=("$m")
    read -r t m < <(run "$new" "$input" -o "$work/b.$ext"); tb+=("$t"); mb+=("$m")
    [ "$ext" = exr ] && da+=("$(decode "$old" "$input" -o "$work/a.exr")") \
                     && db+=("$(decode "$new" "$input" -o "$work/b.exr")")
  done
  cmp -s "$work/a.$ext" "$work/b.$ext" && same=identical || same=DIFFERENT
  a=$(median "${ta[@]}") b=$(median "${tb[@]}")
  echo "$ext out: wall $a -> $b s ($(awk -v a="$a" -v b="$b" 'BEGIN{printf "%.3f", b/a}')x), peak RSS $(median "${ma[@]}") -> $(median "${mb[@]}") KB, output $same"
  if [ "$ext" = exr ] && [ -n "${da[0]:-}" ]; then
    a=$(median "${da[@]}") b=$(median "${db[@]}")
    echo "decode (-v): $a -> $b s ($(awk -v a="$a" -v b="$b" 'BEGIN{printf "%.3f", b/a}')x)"
  fi
done
