#!/usr/bin/env bash
# One array task of a comicpass shot on SLURM: frames FIRST + i*CHUNK to
# FIRST + (i+1)*CHUNK - 1 of the shot, i being SLURM_ARRAY_TASK_ID. Submitted
# by farm/slurm/submit.sh, which sets the array and the variables below:
#   COMICPASS_INPUT   input pattern (render.####.exr)
#   COMICPASS_OUTPUT  output pattern (comic.####.png)
#   COMICPASS_FIRST, COMICPASS_LAST, COMICPASS_CHUNK  the shot's frames
#   COMICPASS_ARGS    further comicpass options, one per line (optional)
#   COMICPASS         the executable (default: comicpass on PATH)
# A requeued or resubmitted task renders only the frames it has no output
# for (--skip-existing; outputs are written atomically), and a task killed
# mid-frame leaves no partial file. The log is comicpass's own, one line
# per frame.
#SBATCH --job-name=comicpass
set -euo pipefail
: "${COMICPASS_INPUT:?} ${COMICPASS_OUTPUT:?} ${COMICPASS_FIRST:?} ${COMICPASS_LAST:?} ${COMICPASS_CHUNK:?}"
task=${SLURM_ARRAY_TASK_ID:?not an array task}
start=$((COMICPASS_FIRST + task * COMICPASS_CHUNK))
end=$((start + COMICPASS_CHUNK - 1))
# Every core SLURM gave the task, for the frames one at a time: the task is
# one frame wide so a kill loses at most one frame's work.
threads=${SLURM_CPUS_PER_TASK:-1}
extra=()
if [ -n "${COMICPASS_ARGS:-}" ]; then mapfile -t extra <<<"$COMICPASS_ARGS"; fi
echo "comicpass task $task of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname): frames $start-$end, $threads threads"
exec "${COMICPASS:-comicpass}" "$COMICPASS_INPUT" --frames "$start-$end" --frames-clamp \
  --skip-existing --jobs 1 --threads "$threads" "${extra[@]}" -o "$COMICPASS_OUTPUT"
