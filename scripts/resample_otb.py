#!/usr/bin/env python3
"""Resample an OTB sequence folder to another frame size (bilinear), ground truth scaled.

usage: resample_otb.py SRC_SEQ DST_SEQ WIDTH HEIGHT
  e.g. python3 scripts/resample_otb.py ../shared/data/otb/Crossing /tmp/hd/Crossing 1280 720
Needs opencv-python(-headless). For the resolution check: the tracker's score on the
resampled copy against the native one.
"""
import os
import re
import sys

import cv2

src, dst, W, H = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
os.makedirs(os.path.join(dst, "img"), exist_ok=True)
files = sorted(os.listdir(os.path.join(src, "img")))
h0, w0 = cv2.imread(os.path.join(src, "img", files[0])).shape[:2]
sx, sy = W / w0, H / h0
for f in files:
    im = cv2.imread(os.path.join(src, "img", f))
    cv2.imwrite(os.path.join(dst, "img", f), cv2.resize(im, (W, H), interpolation=cv2.INTER_LINEAR),
                [cv2.IMWRITE_JPEG_QUALITY, 92])
with open(os.path.join(src, "groundtruth_rect.txt")) as fi, open(os.path.join(dst, "groundtruth_rect.txt"), "w") as fo:
    for line in fi:
        v = [float(t) for t in re.split(r"[,\s]+", line.strip()) if t]
        # OTB boxes are 1-based: scale the 0-based corner
        fo.write(f"{(v[0] - 1) * sx + 1:.2f},{(v[1] - 1) * sy + 1:.2f},{v[2] * sx:.2f},{v[3] * sy:.2f}\n")
