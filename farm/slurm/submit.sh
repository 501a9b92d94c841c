#!/usr/bin/env bash
# Submit a comicpass shot to SLURM as an array job, one task per chunk of
# frames:
#   farm/slurm/submit.sh [--chunk N] [--cpus N] [--sbatch OPTION]... \
#       INPUT OUTPUT FIRST-LAST [COMICPASS OPTION]...
# e.g. farm/slurm/submit.sh --chunk 10 --cpus 4 /shots/010/render.####.exr \
#        /shots/010/comic.####.png 1-240 --look paper
# Prints the job ID (sbatch --parsable). Resubmitting the same command
# renders only the frames that have no output yet. Options after the frame
# range go to comicpass; --sbatch passes one option to sbatch (--sbatch
# --partition=render, --sbatch --wait).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
chunk=10 cpus=1 sbatch_options=()
while [ $# -gt 0 ]; do
  case $1 in
    --chunk) chunk=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --sbatch) sbatch_options+=("$2"); shift 2 ;;
    -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    -*) echo "submit.sh: unknown option $1; expected --chunk, --cpus or --sbatch before INPUT" >&2; exit 2 ;;
    *) break ;;
  esac
done
if [ $# -lt 3 ]; then
  echo "usage: submit.sh [--chunk N] [--cpus N] [--sbatch OPTION]... INPUT OUTPUT FIRST-LAST [COMICPASS OPTION]..." >&2
  exit 2
fi
input=$1 output=$2 range=$3
shift 3
if ! [[ $range =~ ^([0-9]+)-([0-9]+)$ ]] || [ "${BASH_REMATCH[1]}" -gt "${BASH_REMATCH[2]}" ]; then
  echo "submit.sh: frame range '$range': expected FIRST-LAST with FIRST <= LAST (e.g. 1-240)" >&2
  exit 2
fi
first=${BASH_REMATCH[1]} last=${BASH_REMATCH[2]}
if ! [[ $chunk =~ ^[1-9][0-9]*$ && $cpus =~ ^[1-9][0-9]*$ ]]; then
  echo "submit.sh: --chunk $chunk --cpus $cpus: expected positive whole numbers" >&2
  exit 2
fi
tasks=$(( (last - first) / chunk + 1 ))
args=$(printf '%s\n' "$@")
COMICPASS_INPUT=$input COMICPASS_OUTPUT=$output COMICPASS_FIRST=$first \
COMICPASS_LAST=$last COMICPASS_CHUNK=$chunk COMICPASS_ARGS=$args \
  exec sbatch --parsable --array="0-$((tasks - 1))" --cpus-per-task="$cpus" \
    --export=ALL "${sbatch_options[@]}" "$here/comicpass.sbatch"
