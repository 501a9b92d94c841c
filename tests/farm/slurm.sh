#!/usr/bin/env bash
# A real single-node SLURM cluster on localhost: munge, slurmctld and slurmd
# with their own config, ports, state and temp folders, stopped by PID at
# the end. A 12-frame shot goes through farm/slurm/submit.sh as 4 array
# tasks of 3 frames, and the test checks:
#   - the 12 outputs are byte-identical to a local run;
#   - an array task cancelled mid-frame (scancel JOB_INDEX) leaves no
#     partial file;
#   - resubmitting the shot renders only the missing frames.
# usage: slurm.sh COMICPASS SOURCE_DIR; exits 77 (skipped) when the
# cluster cannot start here (not root, no SLURM or munge installed).
set -euo pipefail
comicpass=$1 source_dir=$2
skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "starting slurmd needs root (found uid $(id -u))"
for tool in munged slurmctld slurmd sbatch scancel squeue oiiotool; do
  command -v "$tool" >/dev/null || skip "$tool is not installed (.ci/install-deps installs slurmctld, slurmd, slurm-client and munge)"
done

work=$(mktemp -d /tmp/comicpass-slurm.XXXXXX)
chmod 755 "$work"
pids=()
stop() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "${keep:-0}" = 1 ]; then echo "kept $work"; else rm -rf "$work"; fi
}
trap stop EXIT
fail() {
  echo "FAIL: $*"
  for log in "$work"/*.log; do echo "--- $log"; tail -n 20 "$log"; done
  exit 1
}
# started PIDFILE: the daemon's PID once it has written it.
started() {
  for _ in $(seq 100); do
    [ -s "$1" ] && { pids+=("$(cat "$1")"); return 0; }
    sleep 0.1
  done
  fail "no PID file $1"
}

# Ports of our own, away from SLURM's defaults (6817, 6818).
port=$((20000 + $$ % 20000))
ctld_port=$port slurmd_port=$((port + 1))
node=$(hostname -s)

# munge: its own key, socket and state.
mkdir -m 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge.log" \
  --seed-file="$work/munge/seed" || fail "munged did not start"
started "$work/munge/munged.pid"

mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<CONF
ClusterName=comicpass-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
SlurmdTimeout=30
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -f "$SLURM_CONF" -i || fail "slurmctld did not start"
started "$work/slurmctld.pid"
slurmd -f "$SLURM_CONF" -N "$node" || fail "slurmd did not start"
started "$work/slurmd.pid"
for _ in $(seq 100); do
  state=$(sinfo -h -n "$node" -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || fail "node $node is '$state', not idle"

# The shot: 12 frames of 1920x1080 (the wide test frame enlarged, box
# filter, so a frame takes long enough to be cancelled in the middle),
# made different per frame by the outline's boil.
mkdir -p "$work/shot" "$work/local" "$work/farm"
oiiotool "$source_dir/testdata/blender/wide.exr" --resize:filter=box 1920x1080 -o "$work/shot/big.exr"
for i in $(seq -f %04g 1 12); do ln -s big.exr "$work/shot/render.$i.exr"; done
chmod -R a+rX "$work"
look=(--set outline.boil=2 --set outline.distortion=1.5)
"$comicpass" -q "$work/shot/render.####.exr" --frames 1-12 --jobs 1 "${look[@]}" -o "$work/local/comic.####.png"
cmp -s "$work/local/comic.0001.png" "$work/local/comic.0002.png" && fail "the frames do not differ"

submit() {  # submit OUTPUT_FOLDER [submit.sh options]: the job ID
  local out=$1; shift
  COMICPASS=$comicpass "$source_dir/farm/slurm/submit.sh" --chunk 3 --cpus 1 \
    --sbatch "--output=$work/task_%A_%a.log" "$@" \
    "$work/shot/render.####.exr" "$out/comic.####.png" 1-12 "${look[@]}"
}
wait_job() {  # wait_job ID: until none of its tasks is queued or running
  for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.2
  done
  fail "job $1 still running after 120 s"
}

# 1. The whole shot on the cluster: byte for byte the local run.
job=$(submit "$work/farm" --sbatch --wait) || fail "sbatch --wait failed (job $job)"
for i in $(seq -f %04g 1 12); do
  cmp "$work/local/comic.$i.png" "$work/farm/comic.$i.png" || fail "frame $i differs from the local run"
done
grep -q "frames 1-3, 1 threads" "$work"/task_"${job}"_0.log || fail "task 0's log does not name its chunk"
grep -q "frame 3: wrote" "$work"/task_"${job}"_0.log || fail "task 0's log has no line per frame"
echo "12 frames from 4 array tasks, byte-identical to the local run"

# 2. One array task cancelled in the middle of a frame: no partial file.
mkdir -p "$work/cancel"
job=$(submit "$work/cancel")
for _ in $(seq 300); do
  ls -a "$work/cancel" | grep -q '^\.comic\.000[4-6]\.png\.comicpass-' && break
  sleep 0.05
done
ls -a "$work/cancel" | grep -q '^\.comic\.000[4-6]\.png\.comicpass-' || fail "task 1 never started a frame"
scancel "${job}_1"
wait_job "$job"
leftover=$(ls -a "$work/cancel" | grep '\.comicpass-' || true)
[ -z "$leftover" ] || fail "partial files left by the cancelled task: $leftover"
done_frames=()
for i in $(seq -f %04g 1 12); do
  f=$work/cancel/comic.$i.png
  if [ -e "$f" ]; then
    cmp "$f" "$work/local/comic.$i.png" || fail "frame $i is not the complete frame"
    done_frames+=("$i")
  fi
done
[ ! -e "$work/cancel/comic.0006.png" ] || fail "task 1 finished all its frames before it was cancelled"
grep -qi "cancel" "$work"/task_"${job}"_1.log || fail "task 1's log does not say it was cancelled"
echo "task 1 cancelled mid-frame: no partial file; ${#done_frames[@]} complete frames kept"

# 3. Resubmitted: only the missing frames are rendered.
declare -A before
for i in "${done_frames[@]}"; do before[$i]=$(stat -c %i:%Y.%y "$work/cancel/comic.$i.png"); done
job=$(submit "$work/cancel" --sbatch --wait) || fail "resubmission failed"
for i in $(seq -f %04g 1 12); do
  cmp "$work/local/comic.$i.png" "$work/cancel/comic.$i.png" || fail "frame $i differs after resubmission"
done
for i in "${done_frames[@]}"; do
  [ "${before[$i]}" = "$(stat -c %i:%Y.%y "$work/cancel/comic.$i.png")" ] || fail "frame $i was rendered again"
done
rendered=$(cat "$work"/task_"${job}"_*.log | grep -c ": wrote " || true)
[ "$rendered" = $((12 - ${#done_frames[@]})) ] || fail "resubmission rendered $rendered frames, expected $((12 - ${#done_frames[@]}))"
echo "resubmission rendered the $rendered missing frames only"
