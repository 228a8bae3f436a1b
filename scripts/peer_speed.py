#!/usr/bin/env python3
"""Update rate of llnf-track against OpenCV's KCF and CSRT on the same frames, in one run.

usage: peer_speed.py SEQ_DIR [LLNF_BIN] [-- extra llnf-track args]
  e.g. python3 scripts/peer_speed.py ../shared/data/otb/BoBoT-ped-a target/release/llnf-track

Each tracker is initialised on the first ground-truth box and updated on every other frame,
one thread; only the update calls are timed (llnf-track: its `tracker_fps` from --stats, the
time inside `update`, decoding excluded). Needs opencv-contrib-python(-headless).
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import cv2

args = sys.argv[1:]
extra = []
if "--" in args:
    extra = args[args.index("--") + 1:]
    args = args[: args.index("--")]
seq = args[0]
binary = args[1] if len(args) > 1 else "target/release/llnf-track"
cv2.setNumThreads(1)
files = sorted(os.listdir(os.path.join(seq, "img")))
frames = [cv2.imread(os.path.join(seq, "img", f)) for f in files]
with open(os.path.join(seq, "groundtruth_rect.txt")) as f:
    x, y, w, h = [float(v) for v in f.readline().replace("\t", ",").split(",")[:4]]
box = (int(x - 1), int(y - 1), int(w), int(h))


def rate(make):
    t = make()
    t.init(frames[0], box)
    secs = 0.0
    for im in frames[1:]:
        t0 = time.perf_counter()
        t.update(im)
        secs += time.perf_counter() - t0
    return (len(frames) - 1) / secs


def kcf():
    p = cv2.TrackerKCF_Params()
    p.detect_thresh = 0.0
    return cv2.TrackerKCF_create(p)


def llnf(*more):
    with tempfile.TemporaryDirectory() as d:
        st = os.path.join(d, "st.json")
        subprocess.run([binary, "track", seq, "--backend", "cpu", "-q", "-o", os.path.join(d, "b.txt"),
                        "--stats", st, *more, *extra], check=True)
        return json.load(open(st))["tracker_fps"]


rows = [("llnf-track default", llnf()), ("llnf-track LLNF only (--set cf=0)", llnf("--set", "cf=0")),
        ("OpenCV KCF", rate(kcf)), ("OpenCV CSRT", rate(cv2.TrackerCSRT_create))]
ours = rows[0][1]
print(f"{os.path.basename(seq.rstrip('/'))}: {frames[0].shape[1]}x{frames[0].shape[0]}, {len(frames)} frames")
for name, r in rows:
    print(f"  {name:<36} {r:8.0f} updates/s  ({1e3 / r:.3f} ms)   llnf-track default is {ours / r:5.1f}x")
