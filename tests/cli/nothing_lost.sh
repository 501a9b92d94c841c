#!/usr/bin/env bash
# Hostile inputs and interrupted runs, each made by the test itself: the
# exit code and the message, no output left behind, nothing blocking.
# usage: nothing_lost.sh CASE COMICPASS SHAPES.exr SIDECAR.exr WORKDIR
set -u
case_name=$1 comicpass=$2 shapes=$3 sidecar=$4 work=$5/$1
check=$(dirname "$0")/check.sh
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
expect() { timeout 60 bash "$check" "$@"; }
repeat() { local out="" i; for ((i = 0; i < $2; i++)); do out+=$1; done; printf '%s' "$out"; }
# The sidecar sample's EXR with its manif_file set to $1.
with_manifest_file() {
  oiiotool -q "$sidecar" --sattrib cryptomatte/28322e9/manif_file "$1" -o image/hostile.exr
}
# A 4K frame (a few seconds to render), for interrupting a run mid-write.
big_frame() { oiiotool -q "$shapes" --resize 3840x2160 -o big.exr; }
# Waits (a minute at most: sanitizer builds are slow) for a write to
# start, then sends $1 to the run in $2.
signal_when_writing() {
  for _ in $(seq 1 6000); do
    ls -a | grep -q '\.comicpass-' && break
    sleep 0.01
  done
  kill "-$1" "$2"
}
case $case_name in
  deep_dotted_key)
    printf 'outline%s = 1\n' "$(repeat .a 30000)" >deep.toml
    expect 2 "comicpass: deep\.toml:1: tables nested 30001 deep; a look file may nest them at most 64 deep" \
      out.png "$comicpass" "$shapes" --look deep.toml -o out.png ;;
  deep_headers)
    printf '[outline]\n[outline%s]\n' "$(repeat .a 30000)" >deep.toml
    expect 2 "comicpass: deep\.toml:2: tables nested 30001 deep" out.png "$comicpass" "$shapes" --look deep.toml -o out.png ;;
  sidecar_out_of_folder)
    mkdir image && with_manifest_file ../../../../etc/passwd
    expect 0 "the sidecar manifest '\.\./\.\./\.\./\.\./etc/passwd' \(cryptomatte/28322e9/manif_file\) is not read: it leads out of the image's folder \('\.\.'\); expected a file beside the image" \
      "" "$comicpass" --list-aovs image/hostile.exr ;;
  sidecar_fifo)
    mkdir image && mkfifo image/fifo.json && with_manifest_file fifo.json
    expect 0 "the sidecar manifest 'fifo\.json' .* is not read: it is a FIFO, not a regular file" \
      "" "$comicpass" --list-aovs image/hostile.exr ;;
  sidecar_device)
    mkdir image && ln -s /dev/zero image/zero.json && with_manifest_file zero.json
    expect 0 "comicpass: warning: image/hostile\.exr: Cryptomatte 'crypto_asset': the sidecar manifest 'zero\.json' .* is not read: it is a device, not a regular file.*wrote out\.exr" \
      "" "$comicpass" image/hostile.exr --set-for 'asset:*' outline.radius=3 --passes flat,outline \
      --aov position=crypto_asset --aov albedo=crypto_asset -o out.exr ;;
  display_window)
    oiiotool -q --create 64x64 3 --fullsize 1000000x1000000 -o huge.exr
    expect 1 "comicpass: huge\.exr: part 0 claims a display window of 1000000x1000000 = 1000000000000 pixels, more than the limit of 268435456 \(raise it with --max-pixels" \
      out.png "$comicpass" huge.exr -o out.png ;;
  display_window_stdin)
    oiiotool -q --create 64x64 3 --fullsize 1000000x1000000 -o huge.exr
    expect 1 "comicpass: <stdin>: part 0 claims a display window of 1000000x1000000" \
      out.png bash -c "'$comicpass' - -o out.png < huge.exr" ;;
  stdin_not_exr)
    # Refused at its first bytes: 200 MB of zeros are not read.
    expect 1 "comicpass: <stdin>: not an OpenEXR file: expected the EXR magic number 76 2f 31 01, found 00 00 00 00.*peak [0-9]{4,5} KB" \
      out.exr bash -c "head -c 200000000 /dev/zero | /usr/bin/time -f 'peak %M KB' '$comicpass' - -o out.exr" ;;
  stdin_past_its_header)
    expect 1 "comicpass: <stdin>: more than the [0-9]+ bytes its EXR header accounts for arrived; expected one EXR file on the stream" \
      out.exr bash -c "cat '$shapes' /dev/zero | head -c 300000000 | '$comicpass' - -o out.exr" ;;
  fifo_input)
    mkfifo in.exr
    expect 1 "comicpass: in\.exr: is a FIFO; expected a regular OpenEXR file \(give - to read standard input\)" \
      out.png "$comicpass" in.exr -o out.png ;;
  device_input)
    expect 1 "comicpass: /dev/zero: is a device; expected a regular OpenEXR file" out.png "$comicpass" /dev/zero -o out.png ;;
  fifo_look)
    mkfifo look.toml
    expect 2 "comicpass: --look look\.toml: is a FIFO; expected a TOML look file or one of: comic, paper, print" \
      out.png "$comicpass" "$shapes" --look look.toml -o out.png ;;
  fifo_ocio_config)
    mkfifo config.ocio
    expect 2 "comicpass: --ocio-config config\.ocio: is a FIFO; expected an OpenColorIO config file" \
      out.png "$comicpass" "$shapes" --ocio-config config.ocio -o out.png ;;
  folder_ocio_env)
    mkdir config.ocio
    expect 2 "comicpass: \\\$OCIO \(config\.ocio\) is a folder; expected an OpenColorIO config file" \
      out.png env OCIO=config.ocio "$comicpass" "$shapes" -o out.png ;;
  fifo_strokes)
    mkfifo map.png
    expect 1 "comicpass: map\.png: is a FIFO; expected a PNG strip of tone tiles \(shade\.strokes\)" \
      out.png "$comicpass" "$shapes" --set shade.style=strokes --set shade.strokes=map.png -o out.png ;;
  empty_strokes)
    : >map.png
    expect 1 "comicpass: map\.png: the file is empty \(0 bytes\); expected a PNG strip" \
      out.png "$comicpass" "$shapes" --set shade.style=strokes --set shade.strokes=map.png -o out.png ;;
  truncated_strokes)
    # A good map, cut after its header: libpng's "Read Error" explained.
    oiiotool -q --create 256x64 1 --fill:color=0.5 0,0,256,64 -d uint8 -o whole.png
    head -c 120 whole.png >map.png
    expect 1 "comicpass: map\.png: cannot (decode the PNG|read it): the file ends early or cannot be read \(libpng: Read Error\)" \
      out.png "$comicpass" "$shapes" --set shade.style=strokes --set shade.strokes=map.png -o out.png ;;
  output_is_folder)
    mkdir out.png
    expect 2 "comicpass: -o out\.png: is a folder; expected the name of a file to write" "" "$comicpass" "$shapes" -o out.png ;;
  output_symlink_and_mode)
    # The link is kept and its target replaced; the target keeps its mode.
    "$comicpass" -q "$shapes" --look paper -o frame.png && chmod 600 frame.png && ln -s frame.png link.png \
      && "$comicpass" -q "$shapes" -o link.png && "$comicpass" -q "$shapes" -o fresh.png || exit 1
    [ -L link.png ] || { echo "FAIL: link.png is no longer a link"; exit 1; }
    [ "$(stat -c %a frame.png)" = 600 ] || { echo "FAIL: frame.png has mode $(stat -c %a frame.png), expected 600"; exit 1; }
    cmp frame.png fresh.png || { echo "FAIL: the link's target is not the new frame"; exit 1; }
    echo "the link kept, its target the new frame, mode 600 kept" ;;
  tiff_reproducible)
    "$comicpass" -q "$shapes" -o a.tif && sleep 1.1 && "$comicpass" -q "$shapes" -o b.tif || exit 1
    cmp a.tif b.tif && echo "two TIFFs a second apart: the same bytes" ;;
  sighup_mid_write)
    big_frame
    "$comicpass" big.exr -o out.exr >log.txt 2>&1 &
    pid=$!
    signal_when_writing HUP $pid
    wait $pid; rc=$?
    cat log.txt
    [ $rc = 129 ] || { echo "FAIL: exit $rc, expected 129"; exit 1; }
    grep -q "comicpass: stopped by SIGHUP; the outputs being written were removed" log.txt || { echo "FAIL: no message"; exit 1; }
    if ls -a | grep -q 'comicpass-\|out\.exr'; then echo "FAIL: left: $(ls -a)"; exit 1; fi ;;
  stale_after_sigkill)
    # What SIGKILL leaves is removed by the next run into the folder, once
    # a minute old; a live process's, another host's and a young one stay.
    big_frame
    "$comicpass" big.exr -o out.exr >/dev/null 2>&1 &
    pid=$!
    signal_when_writing KILL $pid
    wait $pid
    left=$(ls -a | grep '\.comicpass-')
    [ -n "$left" ] || { echo "FAIL: SIGKILL left nothing to clean (the run ended first?)"; exit 1; }
    host=${left#.out.exr.comicpass-}; host=${host%%-*}
    touch -d '2 minutes ago' "$left"
    touch -d '2 minutes ago' ".x.exr.comicpass-$host-$$-0.tmp" ".x.exr.comicpass-otherhost-$pid-0.tmp"
    touch ".y.exr.comicpass-$host-$pid-1.tmp"
    "$comicpass" -q "$shapes" -o small.png || exit 1
    [ ! -e "$left" ] || { echo "FAIL: $left was not removed"; exit 1; }
    for kept in ".x.exr.comicpass-$host-$$-0.tmp" ".x.exr.comicpass-otherhost-$pid-0.tmp" ".y.exr.comicpass-$host-$pid-1.tmp"; do
      [ -e "$kept" ] || { echo "FAIL: $kept was removed"; exit 1; }
    done
    echo "removed $left; kept a live process's, another host's and a young file" ;;
  out_of_memory)
    if ldd "$comicpass" | grep -q libasan || nm "$comicpass" 2>/dev/null | grep -q __asan_init; then
      echo "SKIP: a sanitizer build reserves more address space than ulimit -v allows"; exit 77
    fi
    big_frame
    expect 1 "comicpass: big\.exr: out of memory rendering it; expected room for the frame: stream it in strips \(--strips always" \
      out.exr bash -c "ulimit -v 300000; '$comicpass' big.exr --strips never -o out.exr" ;;
  *) echo "unknown case $case_name"; exit 1 ;;
esac
