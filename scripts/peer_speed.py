#!/usr/bin/env python3
"""Update rate of llnf-track against OpenCV's trackers on the same frames, in one run.

usage: peer_speed.py SEQ_DIR... [LLNF_BIN] [--trackers kcf,csrt,nano] [--models DIR]
                     [-- extra llnf-track args]
  e.g. python3 scripts/peer_speed.py ../shared/data/otb/BoBoT-ped-a target/release/llnf-track
       python3 scripts/peer_speed.py ../shared/data/otb --trackers nano

A SEQ_DIR is an OTB sequence folder (img/ and groundtruth_rect.txt) or a folder of them.
Each tracker is initialised on the first ground-truth box and updated on every other frame,
one thread; only the update calls are timed (llnf-track: its `tracker_fps` from --stats, the
time inside `update`, decoding excluded). Per sequence, and pooled over all the frames of
all of them, it prints each tracker's updates per second and how many times faster
llnf-track's default is. Needs opencv-contrib-python(-headless); NanoTrack (`nano`) needs
OpenCV >= 4.10 and its ONNX files (--models, default ../shared/models/nn_trackers beside
the checkout; see opencv_peers.py).
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import cv2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from opencv_peers import check_neural, make  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def usage(msg):
    print(f"peer_speed.py: {msg}", file=sys.stderr)
    print(__doc__.strip().split("\n\n")[1], file=sys.stderr)
    sys.exit(2)


def parse(argv):
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1 :]
        argv = argv[: argv.index("--")]
    seqs, binary, trackers = [], "target/release/llnf-track", ["kcf", "csrt"]
    models = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "models", "nn_trackers"))
    it = iter(argv)
    for a in it:
        if a in ("--trackers", "--models"):
            v = next(it, None)
            if v is None:
                usage(f"{a} needs a value")
            if a == "--trackers":
                trackers = [t for t in v.split(",") if t]
            else:
                models = v
        elif a.startswith("-"):
            usage(f"unknown option {a}")
        elif os.path.isdir(a):
            seqs.append(a)
        elif os.path.isfile(a):
            binary = a
        else:
            usage(f"{a}: no such sequence folder or llnf-track binary")
    if not seqs:
        usage("no sequence folder given")
    return seqs, binary, trackers, models, extra


def sequences(paths):
    out = []
    for p in paths:
        if os.path.isdir(os.path.join(p, "img")):
            out.append(p)
        else:
            subs = sorted(
                os.path.join(p, d) for d in os.listdir(p) if os.path.isdir(os.path.join(p, d, "img"))
            )
            if not subs:
                usage(f"{p}: neither a sequence folder (img/) nor a folder of them")
            out.extend(subs)
    return out


def first_box(seq):
    with open(os.path.join(seq, "groundtruth_rect.txt")) as f:
        x, y, w, h = [float(v) for v in f.readline().replace("\t", ",").replace(" ", ",").split(",")[:4]]
    return (int(x - 1), int(y - 1), int(w), int(h))


def opencv_secs(name, models, frames, box):
    """(updates, seconds inside update) of one OpenCV tracker over the frames."""
    t = make(name, models)
    t.init(frames[0], box)
    secs = 0.0
    for im in frames[1:]:
        t0 = time.perf_counter()
        t.update(im)
        secs += time.perf_counter() - t0
    return len(frames) - 1, secs


def llnf_secs(binary, seq, n, extra):
    """(updates, seconds inside update) of llnf-track's default over the sequence."""
    with tempfile.TemporaryDirectory() as d:
        st = os.path.join(d, "st.json")
        subprocess.run(
            [binary, "track", seq, "--backend", "cpu", "-q", "-o", os.path.join(d, "b.txt"), "--stats", st, *extra],
            check=True,
        )
        fps = json.load(open(st))["tracker_fps"]
    return n - 1, (n - 1) / fps


def main(argv):
    seqs, binary, trackers, models, extra = parse(argv)
    for t in trackers:
        if t in ("nano", "vit"):
            check_neural(t, models)
    cv2.setNumThreads(1)
    names = ["llnf-track default"] + [f"OpenCV {t}" for t in trackers]
    pooled = {n: [0, 0.0] for n in names}
    print(f"OpenCV {cv2.__version__}, one thread; llnf-track: {binary} (CPU backend)")
    for seq in sequences(seqs):
        files = sorted(os.listdir(os.path.join(seq, "img")))
        frames = [cv2.imread(os.path.join(seq, "img", f)) for f in files]
        box = first_box(seq)
        rows = [("llnf-track default", llnf_secs(binary, seq, len(frames), extra))]
        rows += [(f"OpenCV {t}", opencv_secs(t, models, frames, box)) for t in trackers]
        ours = rows[0][1][0] / rows[0][1][1]
        h, w = frames[0].shape[:2]
        print(f"{os.path.basename(seq.rstrip('/'))}: {w}x{h}, {len(frames)} frames")
        for name, (k, s) in rows:
            pooled[name][0] += k
            pooled[name][1] += s
            r = k / s
            print(f"  {name:<24} {r:8.0f} updates/s  ({1e3 / r:.3f} ms)   llnf-track default is {ours / r:5.1f}x")
    if len(sequences(seqs)) > 1:
        k0, s0 = pooled["llnf-track default"]
        ours = k0 / s0
        print(f"pooled over {k0} updates")
        for name in names:
            k, s = pooled[name]
            r = k / s
            print(f"  {name:<24} {r:8.0f} updates/s  ({1e3 / r:.3f} ms)   llnf-track default is {ours / r:5.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
