#!/usr/bin/env python3
"""Run OpenCV's trackers (the peers llnf-track is compared with) over OTB sequence folders.

Writes OUT/<tracker>/<sequence>.txt (OTB boxes, 1-based) and prints updates per second
(time inside tracker.update only, single thread), so that

    llnf-track eval DATA --compare csrt=OUT/csrt --compare kcf=OUT/kcf --report R

puts them in the same tables and plots. Needs opencv-contrib-python(-headless) >= 4.5.

usage: opencv_peers.py DATA_DIR OUT_DIR [--trackers csrt,kcf]
"""
import argparse
import json
import os
import sys
import time

import cv2


def make(name):
    if name == "csrt":
        return cv2.TrackerCSRT_create()
    if name == "kcf":
        p = cv2.TrackerKCF_Params()
        p.detect_thresh = 0.0  # never report "lost": the box is always kept
        return cv2.TrackerKCF_create(p)
    raise SystemExit(f"unknown tracker {name!r}")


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
    a = ap.parse_args()
    cv2.setNumThreads(1)
    stats = {}
    for name in a.trackers.split(","):
        os.makedirs(os.path.join(a.out, name), exist_ok=True)
        total_t, total_n = 0.0, 0
        for seq in sequences(a.data):
            frames = sorted(f for f in os.listdir(os.path.join(seq, "img")) if f.lower().endswith((".jpg", ".png")))
            img = cv2.imread(os.path.join(seq, "img", frames[0]))
            box = first_box(seq)
            t = make(name)
            t.init(img, tuple(int(round(x)) for x in box))
            lines = [f"{box[0] + 1:.2f},{box[1] + 1:.2f},{box[2]:.2f},{box[3]:.2f}"]
            for fr in frames[1:]:
                img = cv2.imread(os.path.join(seq, "img", fr))
                t0 = time.perf_counter()
                ok, b = t.update(img)
                total_t += time.perf_counter() - t0
                total_n += 1
                if ok:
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
