#!/usr/bin/env python3
"""KCF (OpenCV, detection threshold 0, one thread) updates per second at 320x240 ...
1920x1080 on the synthetic 'smooth' sequence scaled by nearest neighbour - the same frames
as benches/tracker.rs's update_resolution group.

usage: kcf_resolution.py SYNTH_SEQ_DIR   (e.g. after: llnf-track synth --out /tmp/s --scenario smooth)
"""
import os
import sys
import time

import cv2

seq = sys.argv[1]
cv2.setNumThreads(1)
files = sorted(os.listdir(os.path.join(seq, "img")))
base = [cv2.imread(os.path.join(seq, "img", f)) for f in files]
with open(os.path.join(seq, "groundtruth_rect.txt")) as f:
    x, y, w, h = [float(v) for v in f.readline().split(",")]
for W, H in [(320, 240), (640, 480), (1280, 720), (1920, 1080)]:
    sx, sy = W / 320, H / 240
    frames = [cv2.resize(im, (W, H), interpolation=cv2.INTER_NEAREST) for im in base]
    p = cv2.TrackerKCF_Params()
    p.detect_thresh = 0.0
    t = cv2.TrackerKCF_create(p)
    t.init(frames[0], (int((x - 1) * sx), int((y - 1) * sy), int(w * sx), int(h * sy)))
    n, secs = 0, 0.0
    for im in frames[1:]:
        t0 = time.perf_counter()
        t.update(im)
        secs += time.perf_counter() - t0
        n += 1
    print(f"KCF {W}x{H}: {n / secs:.0f} updates/s")
