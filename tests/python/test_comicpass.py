"""comicpass from Python: the module against the command line, on the
bundled Blender frames. Run by ctest (python.module) with the build's
package on PYTHONPATH, COMICPASS_BIN naming the executable and
COMICPASS_TESTDATA the test data."""

import json
import os
import subprocess
import sys
import textwrap
import threading
import warnings

import numpy as np
import OpenImageIO as oiio
import pytest

import comicpass

DATA = os.environ["COMICPASS_TESTDATA"]
BIN = os.environ["COMICPASS_BIN"]
SHAPES = os.path.join(DATA, "blender", "shapes.exr")
CRYPTO = os.path.join(DATA, "blender", "shapes_crypto.exr")
STEREO = os.path.join(DATA, "blender", "shapes_stereo.exr")


def cli(tmp_path, source, *options, data_type="float"):
    """What the command line writes for `source`, as float32 RGBA."""
    # A name of its own each time: OpenImageIO caches images by name.
    out = str(tmp_path / ("cli%d.exr" % len(list(tmp_path.iterdir()))))
    subprocess.run([BIN, source, "-o", out, "--data-type", data_type, "-q",
                    *options], check=True)
    buf = oiio.ImageBuf(out)
    return buf.get_pixels(oiio.FLOAT, oiio.ROI(buf.roi.xbegin, buf.roi.xend,
                                               buf.roi.ybegin, buf.roi.yend,
                                               0, 1, 0, 4))


def planes_of(path):
    """Every channel of `path` as a 2-D float32 plane, and its string
    attributes: what a host application holds in memory."""
    buf = oiio.ImageBuf(path)
    pixels = buf.get_pixels(oiio.FLOAT)  # (H, W, C), interleaved
    spec = buf.spec()
    planes = {spec.channelnames[c]: pixels[:, :, c]
              for c in range(spec.nchannels)}
    metadata = {a.name: a.value for a in spec.extra_attribs
                if a.type == "string" and a.name != "compression"
                and not a.name.startswith("oiio:")}
    return planes, metadata


def test_render_is_the_cli_exr_bit_for_bit(tmp_path):
    rgba = comicpass.render(SHAPES)
    assert rgba.dtype == np.float32 and rgba.shape == (180, 320, 4)
    assert np.array_equal(rgba.view(np.uint32),
                          cli(tmp_path, SHAPES).view(np.uint32))
    # The default half EXR holds the same pixels cast to half.
    half = cli(tmp_path, SHAPES, data_type="half")
    assert np.array_equal(rgba.astype(np.float16), half.astype(np.float16))
    # A look, parameters and passes, as --look, --set and --passes.
    rgba = comicpass.render(SHAPES, look="paper",
                            params={"outline.radius": 2,
                                    "outline.ink_color": (1, 0, 0)},
                            passes=["flat", "outline"])
    expected = cli(tmp_path, SHAPES, "--look", "paper", "--set",
                   "outline.radius=2", "--set", "outline.ink_color=1,0,0",
                   "--passes", "flat,outline")
    assert np.array_equal(rgba.view(np.uint32), expected.view(np.uint32))
    # The colour options, as --output-space.
    rgba = comicpass.render(SHAPES, output_space="ACEScg")
    expected = cli(tmp_path, SHAPES, "--output-space", "ACEScg")
    assert np.array_equal(rgba.view(np.uint32), expected.view(np.uint32))
    # The bytes of the file: the same frame.
    with open(SHAPES, "rb") as f:
        assert np.array_equal(comicpass.render(f.read()), comicpass.render(SHAPES))


def test_an_output_is_written_from_the_same_render(tmp_path):
    png = tmp_path / "also.png"
    rgba = comicpass.render(SHAPES, output=png)
    assert np.array_equal(rgba, comicpass.render(SHAPES))
    expected = tmp_path / "cli.png"
    subprocess.run([BIN, SHAPES, "-o", str(expected), "-q"], check=True)
    assert png.read_bytes() == expected.read_bytes()
    with pytest.raises(comicpass.Error, match="also.gif"):
        comicpass.render(SHAPES, output=tmp_path / "also.gif")


def write_map(path, darkest):
    """A tonal art map of four flat tones, to `darkest`."""
    tiles = np.repeat(np.linspace(0.9, darkest, 4), 32)[None, :].repeat(32, 0)
    buf = oiio.ImageBuf(oiio.ImageSpec(128, 32, 1, oiio.UINT8))
    buf.set_pixels(oiio.ROI.All, (tiles * 255).astype(np.uint8)[:, :, None])
    assert buf.write(path)


def test_a_users_map_changed_on_disk_is_read_again(tmp_path):
    # Frames rendered call by call share their plan, as a CLI run does,
    # but a map rewritten between them is read again.
    path = str(tmp_path / "map.png")
    write_map(path, 0.5)
    params = {"shade.style": "strokes", "shade.strokes": path}
    first = comicpass.render(SHAPES, params=params)
    assert np.array_equal(comicpass.render(SHAPES, params=params), first)
    stat = os.stat(path)
    write_map(path, 0.0)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))
    assert not np.array_equal(comicpass.render(SHAPES, params=params), first)
    os.remove(path)
    with pytest.raises(comicpass.Error, match="map.png"):
        comicpass.render(SHAPES, params=params)


def test_a_frame_draws_a_comic():
    rgba = comicpass.render(SHAPES)
    # Ink: near-black pixels on a surface, and white paper around it.
    luminance = rgba[:, :, :3] @ np.array([0.2126, 0.7152, 0.0722])
    assert (luminance < 0.05).mean() > 0.01
    assert np.allclose(rgba[0, 0], 1.0)


def test_render_planes_is_render_of_the_file():
    planes, metadata = planes_of(SHAPES)
    assert planes["ViewLayer.Depth.Z"].strides[1] > 4  # a strided view
    from_planes = comicpass.render_planes(planes, metadata=metadata)
    assert np.array_equal(from_planes.view(np.uint32),
                          comicpass.render(SHAPES).view(np.uint32))
    # Planes upside down in memory (negative strides), as a host that
    # keeps its rows from the bottom hands them over: the same frame.
    flipped = {k: np.flipud(np.flipud(v).copy()) for k, v in planes.items()}
    assert flipped["ViewLayer.Depth.Z"].strides[0] < 0
    assert np.array_equal(comicpass.render_planes(flipped, metadata=metadata),
                          from_planes)
    # Contiguous copies, and float64 planes converted: the same frame.
    as_doubles = {k: np.ascontiguousarray(v, dtype=np.float64)
                  for k, v in planes.items()}
    assert np.array_equal(comicpass.render_planes(as_doubles,
                                                  metadata=metadata),
                          from_planes)


def test_bad_inputs_raise_error_naming_them(tmp_path):
    missing = str(tmp_path / "missing.exr")
    with pytest.raises(comicpass.Error, match="missing.exr"):
        comicpass.render(missing)
    text = tmp_path / "notes.exr"
    text.write_text("not an image")
    with pytest.raises(comicpass.Error, match="notes.exr.*expected"):
        comicpass.render(str(text))
    with pytest.raises(comicpass.Error, match="outline.radius"):
        comicpass.render(SHAPES, params={"outline.radius": -4})
    with pytest.raises(comicpass.Error, match="did you mean 'outline"):
        comicpass.render(SHAPES, params={"outline.radios": 2})
    with pytest.raises(comicpass.Error, match="shot7: plane 'B' is 3x2"):
        comicpass.render_planes({"R": np.zeros((4, 4)),
                                 "B": np.zeros((2, 3))}, name="shot7")
    with pytest.raises(comicpass.Error, match="albedo"):
        comicpass.render_planes({"R": np.zeros((4, 4), np.float32)},
                                name="shot7")


def test_list_aovs_is_the_cli_listing():
    listing = json.loads(subprocess.run(
        [BIN, "--list-aovs", "--json", CRYPTO], check=True,
        capture_output=True, text=True).stdout)
    assert comicpass.list_aovs(CRYPTO) == listing
    assert comicpass.list_aovs(CRYPTO)["schema"] == "comicpass.aovs/1"


def test_params_and_looks_are_the_tables():
    listing = json.loads(subprocess.run(
        [BIN, "--list-params", "--json"], check=True, capture_output=True,
        text=True).stdout)
    assert comicpass.params() == listing["params"]
    looks = comicpass.looks()
    assert set(looks) >= {"comic", "paper"}
    assert looks["comic"]["params"] == {}
    assert looks["paper"]["params"]["outline.kernel"] == "square"
    assert "outline.radius" in comicpass.render.__doc__


def test_two_threads_give_the_frames_one_after_the_other_does():
    alone = [comicpass.render(SHAPES, threads=1),
             comicpass.render(CRYPTO, threads=1)]
    together = [None, None]

    def run(i, path):
        together[i] = comicpass.render(path, threads=1)

    threads = [threading.Thread(target=run, args=(0, SHAPES)),
               threading.Thread(target=run, args=(1, CRYPTO))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(alone, together):
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32))


def test_first_renders_from_several_threads_at_once_finish():
    # A fresh interpreter whose first renders of all come from four threads
    # at once, numpy not yet imported: numpy's C API must be looked up at
    # import, not by whichever render gets there first (two of them
    # deadlocked in that lookup's static initialisation).
    script = textwrap.dedent("""
        import sys, threading
        import comicpass
        frames = [None] * 4
        def run(i):
            frames[i] = comicpass.render(sys.argv[1], threads=1)
        threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        import numpy as np
        same = all(np.array_equal(f.view(np.uint32), frames[0].view(np.uint32))
                   for f in frames)
        print("same" if same else "differ")
    """)
    try:
        done = subprocess.run([sys.executable, "-c", script, SHAPES],
                              capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("four first renders at once did not finish in 120 s")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "same"


def test_fallbacks_are_python_warnings():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        comicpass.render(STEREO)
    ours = [w for w in caught if issubclass(w.category, comicpass.Warning)]
    assert ours and "holds one view" in str(ours[0].message)
    assert STEREO in str(ours[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        comicpass.render(STEREO, view="left")  # chosen: no warning
    # A former key still works, and says its new name.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        comicpass.render(SHAPES, params={"outline.color": (1, 0, 0)})
    assert any("outline.ink_color" in str(w.message) for w in caught
               if issubclass(w.category, comicpass.Warning))
    # A setting that would be ignored is refused, as on the command line.
    with pytest.raises(comicpass.Error, match="shade.style=strokes"):
        comicpass.render(SHAPES, params={"shade.strokes": "map.png"})
