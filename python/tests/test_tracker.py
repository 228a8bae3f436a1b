"""The Python API: the same boxes as the command line, every frame layout, every bad input
a Python exception (never a crash), the GIL released for parallel threads."""

import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import llnf_track
from conftest import cli_run, frames_of, gt_box0


def as_f32(boxes):
    return np.asarray(boxes, dtype=np.float64).astype(np.float32)


def track_frames(frames, box, **kw):
    t = llnf_track.Tracker(backend="cpu", **kw)
    t.init(frames[0], box)
    out = [t.bbox]
    for f in frames[1:]:
        ok, b = t.update(f)
        assert isinstance(ok, bool)
        out.append(b)
    return np.array(out)


def test_python_boxes_equal_the_cli_bit_for_bit(crossing, cli, tmp_path):
    want, ev = cli_run(cli, crossing, tmp_path)
    # the whole sequence from its path (decoded ahead in Rust)
    boxes, found, scores = llnf_track.track(crossing, backend="cpu")
    assert boxes.shape == (len(want), 4) and boxes.dtype == np.float64
    assert found.dtype == bool and scores.dtype == np.float32
    np.testing.assert_array_equal(as_f32(boxes), want)
    # frame by frame through Tracker, on frames decoded by load_frame
    frames = frames_of(crossing)
    np.testing.assert_array_equal(as_f32(track_frames(frames, gt_box0(crossing))), want)
    # 0-based here, 1-based in the CLI's OTB output (rounded to 2 decimals there)
    out = tmp_path / "cli.txt"
    r = subprocess.run([str(cli), "track", str(crossing), "--backend", "cpu", "-q", "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    cli_boxes = np.loadtxt(out, delimiter=",")
    assert np.abs(cli_boxes[:, :2] - (boxes[:, :2] + 1.0)).max() <= 0.0051
    assert np.abs(cli_boxes[:, 2:] - boxes[:, 2:]).max() <= 0.0051
    # and an iterable of frames
    b2, f2, s2 = llnf_track.track(iter(frames), init=gt_box0(crossing), backend="cpu")
    np.testing.assert_array_equal(as_f32(b2), want)
    np.testing.assert_array_equal(f2, found)
    np.testing.assert_array_equal(s2, scores)


def test_bgr_rgba_and_grey_frames(crossing):
    frames = frames_of(crossing, 40)
    box = gt_box0(crossing)
    rgb = track_frames(frames, box)
    bgr = track_frames([np.ascontiguousarray(f[:, :, ::-1]) for f in frames], box, channel_order="bgr")
    np.testing.assert_array_equal(bgr, rgb)
    rgba = [np.ascontiguousarray(np.dstack([f, np.full(f.shape[:2], 255, np.uint8)])) for f in frames]
    np.testing.assert_array_equal(track_frames(rgba, box), rgb)
    bgra = [np.ascontiguousarray(np.dstack([f[:, :, ::-1], np.zeros(f.shape[:2], np.uint8)])) for f in frames]
    np.testing.assert_array_equal(track_frames(bgra, box, channel_order="BGR"), rgb)
    # grey: another input, so other boxes, but it tracks (the box stays on the walker)
    grey = [np.ascontiguousarray(f.mean(axis=2).astype(np.uint8)) for f in frames]
    g = track_frames(grey, box)
    dist = np.hypot(*(g[:, :2] + g[:, 2:] / 2 - (rgb[:, :2] + rgb[:, 2:] / 2)).T)
    assert np.median(dist) < 10.0, dist
    assert np.array_equal(track_frames([f[:, :, None] for f in grey], box), g)


def test_boxes_are_zero_based_both_ways(crossing):
    frames = frames_of(crossing, 2)
    x, y, w, h = gt_box0(crossing)
    t = llnf_track.Tracker(backend="cpu")
    t.init(frames[0], (x, y, w, h))
    assert t.bbox == (x, y, w, h)  # the init box is reported as given (0-based, inside)
    # a box hanging over the left edge is clipped at pixel 0 (0-based), not at 1
    t.init(frames[0], (-5.0, 10.0, 20.0, 20.0))
    assert t.bbox == (0.0, 10.0, 15.0, 20.0)


def bad(exc, fn, *words):
    with pytest.raises(exc) as e:
        fn()
    msg = str(e.value)
    for w in words:
        assert w in msg, msg
    return msg


def test_bad_input_raises_named_exceptions(crossing):
    frames = frames_of(crossing, 2)
    f = frames[0]
    box = gt_box0(crossing)
    T = llnf_track.Tracker
    bad(RuntimeError, lambda: T(backend="cpu").update(f), "before init")
    t = T(backend="cpu")
    t.init(f, box)
    bad(ValueError, lambda: t.update(f.astype(np.float32)), "uint8", "float32")
    bad(ValueError, lambda: t.update(f[:, :, :2].copy()), "shape")
    bad(ValueError, lambda: t.update(f[None]), "shape")
    bad(ValueError, lambda: t.update(f[:, ::2]), "C-contiguous", "ascontiguousarray")
    bad(ValueError, lambda: t.update(f[:-1].copy()), "first one's size")
    bad(ValueError, lambda: t.update(f.tolist()), "list")
    bad(ValueError, lambda: t.update(np.zeros((0, 5, 3), np.uint8)), "1..=16384")
    bad(ValueError, lambda: T(backend="cpu").init(f, (5000.0, 10.0, 10.0, 10.0)), "outside")
    bad(ValueError, lambda: T(backend="cpu").init(f, (10.0, 10.0, 0.0, 10.0)), "positive")
    bad(ValueError, lambda: T(backend="cpu").init(f, (float("nan"), 10.0, 5.0, 5.0)), "positive")
    bad(ValueError, lambda: T(nonsense=3), "nonsense")
    bad(ValueError, lambda: T(radius=-1), "radius")
    bad(ValueError, lambda: T(preset="fast"), "preset")
    bad(ValueError, lambda: T(backend="tpu"), "backend")
    bad(ValueError, lambda: T(channel_order="rbg"), "channel_order")
    bad(ValueError, lambda: llnf_track.track([f], backend="cpu"), "init")
    bad(ValueError, lambda: llnf_track.track([], init=box, backend="cpu"), "no frame")
    bad(ValueError, lambda: llnf_track.track("/nonexistent/seq", backend="cpu"), "/nonexistent/seq")
    bad(ValueError, lambda: llnf_track.load_frame("/nonexistent.jpg"), "nonexistent.jpg")
    # overrides are fields, checked as on the command line; a valid one changes the config
    assert llnf_track.config(threshold=0.7)["threshold"]["value"] == pytest.approx(0.7)
    assert llnf_track.config(hue="circular")["hue"]["value"] == "circular"
    assert llnf_track.config()["hue"]["value"] != "circular"


def test_a_gpu_failure_is_a_runtime_error(crossing):
    # in a child process: no adapter matches the name, so the GPU cannot be opened
    code = (
        "import llnf_track, numpy as np\n"
        "t = llnf_track.Tracker(backend='gpu')\n"
        "try:\n"
        "    t.init(np.zeros((32, 32, 3), np.uint8), (4, 4, 8, 8))\n"
        "except RuntimeError as e:\n"
        "    print('RuntimeError', e)\n"
    )
    env = dict(os.environ, WGPU_ADAPTER_NAME="no-such-adapter-anywhere")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "RuntimeError GPU" in r.stdout, r.stdout + r.stderr


def test_two_threads_give_the_sequential_boxes(crossing, bobot):
    jobs = [(frames_of(crossing, 60), gt_box0(crossing)), (frames_of(bobot, 60), gt_box0(bobot))]
    alone = [track_frames(fr, b) for fr, b in jobs]
    out = [None, None]

    def work(k):
        out[k] = track_frames(*jobs[k])

    ts = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for k in range(2):
        np.testing.assert_array_equal(out[k], alone[k])


class Counter:
    """A Python thread that counts while it holds the GIL, yielding it after every count
    (``time.sleep(0)``). With a switch interval far longer than the test, the main thread
    gives the GIL up only where it blocks or where Rust releases it: what the counter adds
    across a call counts only while that call ran without the GIL."""

    def __enter__(self):
        self.n, self._stop = 0, False
        self._old = sys.getswitchinterval()
        sys.setswitchinterval(1000.0)
        started = threading.Event()

        def count():
            started.set()
            while not self._stop:
                self.n += 1
                time.sleep(0)

        self._t = threading.Thread(target=count, daemon=True)
        self._t.start()
        started.wait()
        return self

    def during(self, fn, *args):
        """``fn(*args)`` and how many times the counter counted while it ran."""
        before = self.n
        r = fn(*args)
        return r, self.n - before

    def __exit__(self, *exc):
        self._stop = True
        self._t.join()
        sys.setswitchinterval(self._old)


def test_update_and_track_release_the_gil(crossing):
    frames = frames_of(crossing, 60)
    box = gt_box0(crossing)
    t = llnf_track.Tracker(backend="cpu")
    with Counter() as c:
        _, n_init = c.during(t.init, frames[0], box)
        counts = [c.during(t.update, f)[1] for f in frames[1:]]
        # the whole sequence from its path: decoded and tracked in Rust, in one call
        (boxes, _, _), n_path = c.during(lambda: llnf_track.track(crossing, backend="cpu"))
    # another Python thread ran inside init, inside the updates and inside track(path)
    assert n_init > 0, n_init
    assert sum(counts) > 0, counts
    assert n_path > 0, n_path
    # and the main thread's own Python between the calls ran without it (the counter's
    # yields were not a way around the GIL): a pure-Python loop adds nothing
    with Counter() as c:
        _, n_py = c.during(lambda: sum(range(200_000)))
    assert n_py == 0, n_py
    # the boxes are those of a run without the counter
    np.testing.assert_array_equal(boxes, llnf_track.track(crossing, backend="cpu")[0])


def test_config_lists_every_field_with_units_and_ranges():
    c = llnf_track.config("paper")
    assert len(c) > 50
    assert c["clusters"]["value"] == 10 and c["clusters"]["origin"] == "paper"
    assert c["clusterer"]["value"] == "pso"
    for name, f in c.items():
        assert set(f) == {"value", "stage", "range", "unit", "origin", "help"}, name
    assert llnf_track.config()["clusterer"]["value"] == "kmeans"


def test_multitracker_matches_single_trackers(crossing):
    frames = frames_of(crossing, 30)
    box = gt_box0(crossing)
    targets = [(1, 0, box), (2, 5, (20.0, 20.0, 30.0, 30.0)), (3, 2, (900.0, 900.0, 5.0, 5.0))]
    mt = llnf_track.MultiTracker(targets, backend="cpu", threads=2)
    rows = [mt.step(f) for f in frames]
    assert mt.failures and mt.failures[0][0] == 3 and "outside" in mt.failures[0][2]
    mine = np.array([b for r in rows for (i, ok, b, s) in r if i == 1])
    alone = track_frames(frames, box, seed=llnf_track.derive_seed(0, 1))
    np.testing.assert_array_equal(mine, alone)
    assert sum(1 for r in rows for row in r if row[0] == 2) == 25


def test_gpu_backend_gives_the_cpu_boxes(crossing):
    frames = frames_of(crossing, 40)
    box = gt_box0(crossing)
    t = llnf_track.Tracker(backend="gpu")
    try:
        t.init(frames[0], box)
    except RuntimeError as e:
        if os.environ.get("LLNF_REQUIRE_GPU") == "1":
            raise
        pytest.skip(f"no GPU adapter: {e}")
    assert t.backend == "gpu" and t.adapter
    out = [t.bbox] + [t.update(f)[1] for f in frames[1:]]
    # the parity tests' tolerance (lavapipe in CI)
    assert np.abs(np.array(out) - track_frames(frames, box)).max() <= 0.05
