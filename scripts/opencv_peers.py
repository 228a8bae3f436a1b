#!/usr/bin/env python3
"""Run OpenCV's trackers (the peers llnf-track is compared with) over OTB sequence folders.

Writes OUT/<tracker>/<sequence>.txt (OTB boxes, 1-based) and prints updates per second
(time inside tracker.update only, single thread), so that

    llnf-track eval DATA --compare csrt=OUT/csrt --compare kcf=OUT/kcf --report R

puts them in the same tables and plots. Needs opencv-contrib-python(-headless) >= 4.5 for
CSRT and KCF; the neural trackers need OpenCV >= 4.10 and their ONNX files (--models, default
../shared/models/nn_trackers beside the checkout):

- nano: cv2.TrackerNano with NanoTrack v2 (nanotrack_backbone_sim.onnx, nanotrack_head_sim.onnx)
- vit:  cv2.TrackerVit with vitTracker_2023sep08.onnx. OpenCV 4.11-4.14 and 5.0 normalise its
  input with wrong per-channel scales (about 64 % -> 16 % mean IoU on Crossing); 4.10 and 5.1
  are right, and on the others the script refuses to run it.

usage: opencv_peers.py DATA_DIR OUT_DIR [--trackers csrt,kcf,nano,vit] [--models DIR]
"""
import argparse
import json
import os
import sys
import time

import cv2


def opencv_version():
    return tuple(int(x) for x in cv2.__version__.split(".")[:2])


def model(models, file):
    path = os.path.join(models, file)
    if not os.path.isfile(path):
        raise SystemExit(f"opencv_peers.py: {path}: no such model file (see --models)")
    return path


def check_neural(name, models):
    """A clear stop where a neural tracker cannot run as measured."""
    v = opencv_version()
    if v < (4, 10):
        raise SystemExit(f"opencv_peers.py: {name} needs OpenCV >= 4.10, this is {cv2.__version__}")
    if name == "vit" and ((4, 11) <= v <= (4, 14) or v[0] == 5 and v[1] == 0):
        raise SystemExit(
            f"opencv_peers.py: vit: OpenCV {cv2.__version__} mis-normalises VitTrack's input; use 4.10 or 5.1"
        )
    if name == "nano":
        model(models, "nanotrack_backbone_sim.onnx")
        model(models, "nanotrack_head_sim.onnx")
    if name == "vit":
        model(models, "vitTracker_2023sep08.onnx")


def make(name, models):
    if name == "csrt":
        return cv2.TrackerCSRT_create()
    if name == "kcf":
        p = cv2.TrackerKCF_Params()
        p.detect_thresh = 0.0  # never report "lost": the box is always kept
        return cv2.TrackerKCF_create(p)
    if name == "nano":
        p = cv2.TrackerNano_Params()
        p.backbone = model(models, "nanotrack_backbone_sim.onnx")
        p.neckhead = model(models, "nanotrack_head_sim.onnx")
        return cv2.TrackerNano_create(p)
    if name == "vit":
        p = cv2.TrackerVit_Params()
        p.net = model(models, "vitTracker_2023sep08.onnx")
        return cv2.TrackerVit_create(p)
    raise SystemExit(f"opencv_peers.py: unknown tracker {name!r} (csrt, kcf, nano, vit)")


def sequences(root):
    if os.path.isdir(os.path.join(root, "img")):
        return [root]
    return sorted(os.path.join(root, d) for d in os.listdir(root) if os.path.isdir(os.path.join(root, d, "img")))


def first_box(seq):
    with open(os.path.join(seq, "groundtruth_rect.txt")) as f:
        v = [float(x) for x in f.readline().replace("\t", ",").replace(" ", ",").split(",") if x]
    return (v[0] - 1, v[1] - 1, v[2], v[3])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("data")
    ap.add_argument("out")
    ap.add_argument("--trackers", default="csrt,kcf")
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--models", default=os.path.join(here, "..", "..", "shared", "models", "nn_trackers"))
    a = ap.parse_args()
    cv2.setNumThreads(1)
    names = a.trackers.split(",")
    for name in names:
        if name in ("nano", "vit"):
            check_neural(name, a.models)
    stats = {}
    for name in names:
        os.makedirs(os.path.join(a.out, name), exist_ok=True)
        total_t, total_n = 0.0, 0
        for seq in sequences(a.data):
            frames = sorted(f for f in os.listdir(os.path.join(seq, "img")) if f.lower().endswith((".jpg", ".png")))
            img = cv2.imread(os.path.join(seq, "img", frames[0]))
            box = first_box(seq)
            t = make(name, a.models)
            t.init(img, tuple(int(round(x)) for x in box))
            lines = [f"{box[0] + 1:.2f},{box[1] + 1:.2f},{box[2]:.2f},{box[3]:.2f}"]
            for fr in frames[1:]:
                img = cv2.imread(os.path.join(seq, "img", fr))
                t0 = time.perf_counter()
                ok, b = t.update(img)
                total_t += time.perf_counter() - t0
                total_n += 1
                if ok:  # a tracker that reports failure holds its last box, as OTB's OPE does
                    box = b
                lines.append(f"{box[0] + 1:.2f},{box[1] + 1:.2f},{box[2]:.2f},{box[3]:.2f}")
            with open(os.path.join(a.out, name, os.path.basename(seq) + ".txt"), "w") as f:
                f.write("\n".join(lines) + "\n")
        stats[name] = {"updates_per_s": total_n / total_t if total_t else 0.0, "frames": total_n}
        print(f"{name}: {total_n} updates, {stats[name]['updates_per_s']:.0f} updates/s (one thread)", file=sys.stderr)
    json.dump(stats, sys.stdout)
    print()


if __name__ == "__main__":
    main()
