"""The Python API against the command line beyond the boxes: the found flags and scores of
`.scores.csv`, `track(path, init=...)`, Y4M and video files, `MultiTracker` on the GPU and
with a repeated id, and `config()` against `llnf-track config --json`."""

import json
import os
import shutil
import struct
import subprocess
import zlib

import numpy as np
import pytest

import llnf_track
from conftest import frames_of, gt_box0, gt_boxes


def cli_track(cli, source, out, *args):
    """`llnf-track track SOURCE -o OUT` on the CPU: its boxes (1-based, 2 decimals), found
    flags and scores (4 decimals) from OUT and OUT's `.scores.csv`."""
    r = subprocess.run([str(cli), "track", str(source), "--backend", "cpu", "-q", "-o", str(out), *args],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    boxes = np.loadtxt(out, delimiter=",", ndmin=2)
    csv = np.loadtxt(out.with_suffix(".scores.csv"), delimiter=",", skiprows=1, ndmin=2)
    assert np.array_equal(csv[:, 0], np.arange(1, len(boxes) + 1))
    return boxes, csv[:, 1] == 1, csv[:, 2]


def assert_as_cli(py, cli_out):
    """Python's (boxes 0-based, found, scores) equal the CLI's files up to their rounding."""
    boxes, found, scores = py
    cb, cf, cs = cli_out
    assert boxes.shape == cb.shape
    assert np.abs(cb[:, :2] - (boxes[:, :2] + 1.0)).max() <= 0.0051
    assert np.abs(cb[:, 2:] - boxes[:, 2:]).max() <= 0.0051
    np.testing.assert_array_equal(found, cf)
    assert np.abs(scores.astype(np.float64) - cs).max() <= 0.5e-4 + 1e-6


def write_png(path, rgb):
    """An 8-bit RGB PNG of an H×W×3 uint8 array (lossless, without Pillow)."""
    h, w = rgb.shape[:2]
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))


# The hidden frames of the clip below: the target's box, grown to twice its size, painted
# flat grey on each.
HIDDEN = range(25, 45)


def covered_clip(crossing, root, n=60):
    """Crossing's first `n` frames as an OTB folder of PNG files, the walker painted over on
    the HIDDEN frames: a clip whose found column must hold both values, whatever the
    tracker's accuracy (a target that is not in view is lost)."""
    gt = gt_boxes(crossing, n)
    (root / "img").mkdir(parents=True)
    for k, f in enumerate(frames_of(crossing, n)):
        if k in HIDDEN:
            f = f.copy()
            x, y, w, h = gt[k]
            x0, y0 = max(int(x - 1 - w / 2), 0), max(int(y - 1 - h / 2), 0)
            f[y0:int(y - 1 + 1.5 * h) + 1, x0:int(x - 1 + 1.5 * w) + 1] = 128
        write_png(root / "img" / f"{k + 1:04d}.png", f)
    (root / "groundtruth_rect.txt").write_text(",".join(f"{v:g}" for v in gt[0]) + "\n")
    return root


def test_found_and_score_equal_the_cli_scores_csv(crossing, cli, tmp_path):
    # a clip in which the target is hidden for 20 frames, so the found column holds both
    # values
    seq = covered_clip(crossing, tmp_path / "covered")
    want = cli_track(cli, seq, tmp_path / "covered.txt")
    assert want[1][:HIDDEN.start].all(), "the walker is found before it is covered"
    assert not want[1][HIDDEN.start + 1:HIDDEN.stop].any(), "a covered target is lost"
    # from the path
    got = llnf_track.track(seq, backend="cpu")
    assert_as_cli(got, want)
    # frame by frame through Tracker: its found and score after each update
    frames = frames_of(seq)
    t = llnf_track.Tracker(backend="cpu")
    t.init(frames[0], gt_box0(seq))
    found, scores = [t.found], [t.score]
    for f in frames[1:]:
        ok, _ = t.update(f)
        assert ok == t.found
        found.append(t.found)
        scores.append(t.score)
    np.testing.assert_array_equal(np.array(found), want[1])
    assert np.abs(np.array(scores, dtype=np.float64) - want[2]).max() <= 0.5e-4 + 1e-6


def test_track_path_with_init_is_the_cli_with_init(crossing, cli, tmp_path):
    # a first box 3 px right of and 2 px below the ground truth's: the init, not the truth
    x, y, w, h = gt_box0(crossing)
    init = (x + 3.0, y + 2.0, w, h)
    got = llnf_track.track(crossing, init=init, backend="cpu")
    assert tuple(got[0][0]) == init
    want = cli_track(cli, crossing, tmp_path / "init.txt",
                     "--init", f"{init[0] + 1},{init[1] + 1},{w},{h}")
    assert_as_cli(got, want)
    # and not the ground truth's run
    plain = llnf_track.track(crossing, backend="cpu")[0]
    assert not np.array_equal(plain, got[0])


def write_y4m(path, frames):
    """A Y4M file (4:4:4, BT.601 limited range) of RGB frames."""
    h, w = frames[0].shape[:2]
    with open(path, "wb") as f:
        f.write(f"YUV4MPEG2 W{w} H{h} F25:1 Ip A1:1 C444\n".encode())
        for fr in frames:
            r, g, b = (fr[:, :, k].astype(np.float32) for k in range(3))
            yuv = [16.0 + 0.257 * r + 0.504 * g + 0.098 * b,
                   128.0 - 0.148 * r - 0.291 * g + 0.439 * b,
                   128.0 + 0.439 * r - 0.368 * g - 0.071 * b]
            f.write(b"FRAME\n")
            for p in yuv:
                f.write(np.clip(np.rint(p), 0, 255).astype(np.uint8).tobytes())


def test_y4m_file_is_tracked_as_the_cli_does(crossing, cli, tmp_path):
    frames = frames_of(crossing, 30)
    clip = tmp_path / "clip.y4m"
    write_y4m(clip, frames)
    x, y, w, h = gt_box0(crossing)
    # a Y4M file has no ground truth: init is needed, and named when missing
    with pytest.raises(ValueError, match="init"):
        llnf_track.track(clip, backend="cpu")
    got = llnf_track.track(clip, init=(x, y, w, h), backend="cpu")
    assert got[0].shape == (30, 4)
    want = cli_track(cli, clip, tmp_path / "y4m.txt", "--init", f"{x + 1},{y + 1},{w},{h}")
    assert_as_cli(got, want)
    # the walker is followed through the converted pixels too (its centre within 10 px of
    # the run on the original frames)
    rgb = llnf_track.track(iter(frames), init=(x, y, w, h), backend="cpu")[0]
    c = lambda b: b[:, :2] + b[:, 2:] / 2  # noqa: E731
    assert np.hypot(*(c(got[0]) - c(rgb)).T).max() < 10.0


def ffmpeg():
    """ffmpeg on PATH; SKIP without it, a failure under LLNF_REQUIRE_FFMPEG=1 (as in CI)."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    if os.environ.get("LLNF_REQUIRE_FFMPEG") == "1":
        pytest.fail("LLNF_REQUIRE_FFMPEG=1 but ffmpeg is not on PATH")
    pytest.skip("ffmpeg not on PATH")


def test_video_file_is_tracked_as_the_cli_does(crossing, cli, tmp_path):
    exe = ffmpeg()
    clip = tmp_path / "clip.mp4"
    r = subprocess.run([exe, "-loglevel", "error", "-i", str(crossing / "img" / "%04d.jpg"),
                        "-frames:v", "30", "-pix_fmt", "yuv420p", str(clip)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    x, y, w, h = gt_box0(crossing)
    got = llnf_track.track(str(clip), init=(x, y, w, h), backend="cpu")
    assert got[0].shape == (30, 4)
    want = cli_track(cli, clip, tmp_path / "mp4.txt", "--init", f"{x + 1},{y + 1},{w},{h}")
    assert_as_cli(got, want)


def multi_rows(mt, frames):
    rows = [mt.step(f) for f in frames]
    return {i: np.array([b for r in rows for (j, _, b, _) in r if j == i])
            for i in {row[0] for r in rows for row in r}}


def test_multitracker_on_the_gpu_gives_the_cpu_boxes(crossing):
    frames = frames_of(crossing, 30)
    targets = [(1, 0, gt_box0(crossing)), (2, 4, (20.0, 20.0, 30.0, 30.0))]
    try:
        mt = llnf_track.MultiTracker(targets, backend="gpu", threads=2)
    except RuntimeError as e:
        if os.environ.get("LLNF_REQUIRE_GPU") == "1":
            raise
        pytest.skip(f"no GPU adapter: {e}")
    gpu = multi_rows(mt, frames)
    assert mt.backend == "gpu" and mt.adapter
    assert not mt.failures
    cpu = multi_rows(llnf_track.MultiTracker(targets, backend="cpu", threads=2), frames)
    assert sorted(gpu) == [1, 2] and len(gpu[1]) == 30 and len(gpu[2]) == 26
    # the parity tests' tolerance (lavapipe in CI)
    for i in (1, 2):
        assert np.abs(gpu[i] - cpu[i]).max() <= 0.05, i


def test_multitracker_refuses_a_repeated_id(crossing):
    box = gt_box0(crossing)
    with pytest.raises(ValueError) as e:
        llnf_track.MultiTracker([(1, 0, box), (2, 0, box), (1, 3, box)], backend="cpu")
    # named by the list's indices, not by the lines of the command line's --targets file
    assert str(e.value) == "targets[2]: id 1 is already used by targets[0]", str(e.value)


def test_config_has_the_cli_config_json_fields(cli):
    for preset in ("default", "paper"):
        r = subprocess.run([str(cli), "config", "--preset", preset, "--json"],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        fields = json.loads(r.stdout)["fields"]
        ours = llnf_track.config(preset)
        assert len(ours) == len(fields), preset
        assert set(ours) == {f["name"] for f in fields}, preset
