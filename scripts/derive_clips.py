#!/usr/bin/env python3
"""Derive more OTB sequences from annotated ones: each clip played backwards (`-rev`), and
with every 2nd frame (`-skip2`, twice the motion a frame) and every 3rd frame from the
second (`-skip3`). The frames are symbolic links to the source's; the ground truth is the
source's lines in the new order. Footage no tracker choice was made on, for a check of
failure modes that does not need new annotations:

    python3 scripts/derive_clips.py ../shared/data/otb /tmp/derived
    llnf-track eval /tmp/derived --protocol ope,sre --seed 0-4 --backend cpu

usage: derive_clips.py SRC_DIR DST_DIR [--clips A,B,...]
"""
import argparse
import os
import sys


def frames(seq):
    img = os.path.join(seq, "img")
    names = sorted(n for n in os.listdir(img) if n.lower().endswith((".jpg", ".jpeg", ".png")))
    return [os.path.join(img, n) for n in names]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("src", help="folder of OTB sequences (img/ and groundtruth_rect.txt each)")
    ap.add_argument("dst", help="folder to write the derived sequences into")
    ap.add_argument("--clips", help="comma-separated sequence names (default: every sequence in SRC)")
    a = ap.parse_args()
    if not os.path.isdir(a.src):
        sys.exit(f"derive_clips.py: {a.src}: not a folder")
    names = a.clips.split(",") if a.clips else sorted(
        n for n in os.listdir(a.src) if os.path.isfile(os.path.join(a.src, n, "groundtruth_rect.txt"))
    )
    if not names:
        sys.exit(f"derive_clips.py: {a.src}: no sequence with img/ and groundtruth_rect.txt")
    for name in names:
        seq = os.path.join(a.src, name)
        gt_path = os.path.join(seq, "groundtruth_rect.txt")
        if not os.path.isfile(gt_path):
            sys.exit(f"derive_clips.py: {gt_path}: missing")
        imgs = frames(seq)
        with open(gt_path) as f:
            gt = [line.rstrip("\n") for line in f if line.strip()]
        if len(gt) != len(imgs):
            sys.exit(f"derive_clips.py: {gt_path}: {len(gt)} boxes for {len(imgs)} frames")
        n = len(imgs)
        for suffix, order in [
            ("rev", list(range(n))[::-1]),
            ("skip2", list(range(0, n, 2))),
            ("skip3", list(range(1, n, 3))),
        ]:
            out = os.path.join(a.dst, f"{name}-{suffix}")
            os.makedirs(os.path.join(out, "img"), exist_ok=True)
            for k, i in enumerate(order):
                ext = os.path.splitext(imgs[i])[1]
                link = os.path.join(out, "img", f"{k + 1:04d}{ext}")
                if os.path.lexists(link):
                    os.remove(link)
                os.symlink(os.path.abspath(imgs[i]), link)
            with open(os.path.join(out, "groundtruth_rect.txt"), "w") as f:
                f.write("\n".join(gt[i] for i in order) + "\n")
            print(f"{out}: {len(order)} frames")


if __name__ == "__main__":
    main()
