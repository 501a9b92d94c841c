#!/usr/bin/env bash
# A write that runs out of room fails, never silently: on a small tmpfs,
# for every output format, over a sweep of free space from none to more
# than the frame needs (a step of a page, tmpfs's unit), every run either
# exits 0 with the frame byte for byte as written on a roomy disk, or
# exits 1 saying "No space left on device" about the output, with the
# frame that was there before left as it was and no temporary file left.
# A stereo input's other view is spooled beside the output first: its
# failures name the output and the view.
# usage: disk_full.sh COMICPASS INPUT STEREO_INPUT WORKDIR
# Needs to mount a tmpfs (root): exits 77 (skipped) where it cannot.
set -u
comicpass=$1 mono=$2 stereo=$3 work=$4
mkdir -p "$work"
work=$(cd "$work" && pwd)
disk="$work/disk"
mkdir -p "$disk"
mountpoint -q "$disk" && umount "$disk"
if ! mount -t tmpfs -o size=1m tmpfs "$disk" 2>/dev/null; then
  echo "SKIP: cannot mount a tmpfs at $disk (needs root)"
  exit 77
fi
trap 'umount "$disk"' EXIT
page=4096
status=0 runs=0 failures=0
for kind in exr png jpg tif stereo.exr; do
  ext=${kind#stereo.}
  input=$mono; [ "$kind" = stereo.exr ] && input=$stereo
  # The frame, and the different frame it is to replace, on a roomy disk.
  "$comicpass" "$input" -o "$work/new.$ext" >/dev/null 2>&1 || { echo "FAIL: $kind on a roomy disk"; exit 1; }
  "$comicpass" "$input" --look paper -o "$work/old.$ext" >/dev/null 2>&1 || exit 1
  new_size=$(stat -c %s "$work/new.$ext")
  for ((free = 0; free <= new_size + 4 * page; free += page)); do
    rm -rf "${disk:?}"/* "$disk"/.[!.]* 2>/dev/null
    cp "$work/old.$ext" "$disk/out.$ext"
    avail=$(df -B1 --output=avail "$disk" | tail -1)
    if ((avail > free)); then
      head -c $((avail - free)) /dev/zero >"$disk/fill" 2>/dev/null
    fi
    out=$("$comicpass" "$input" -o "$disk/out.$ext" 2>&1)
    rc=$?
    runs=$((runs + 1))
    what="free $free of $new_size bytes, $kind"
    if [ $rc = 0 ]; then
      if ! cmp -s "$disk/out.$ext" "$work/new.$ext"; then
        echo "FAIL ($what): exit 0 but the file is not the frame: $out"; status=1
      fi
    else
      failures=$((failures + 1))
      if [ $rc != 1 ] || ! grep -Eq "out\.$ext( \(its view '[a-z]+', spooled beside it\))?: could not write the image: No space left on device" <<<"$out"; then
        echo "FAIL ($what): exit $rc, expected 1 and 'No space left on device' about the output: $out"; status=1
      fi
      if ! cmp -s "$disk/out.$ext" "$work/old.$ext"; then
        echo "FAIL ($what): the frame that was there was changed"; status=1
      fi
    fi
    if ls -a "$disk" | grep -q comicpass; then
      echo "FAIL ($what): a temporary file was left: $(ls -a "$disk")"; status=1
    fi
  done
done
echo "$runs runs, $failures of them out of room, every one reported"
exit $status
