#!/usr/bin/env python3
"""Throughput of `llnf-track trax` against `llnf-track track` on the same frames (a
measurement for docs/vot.md, not a test: CI does not run it). Standard library only.

Usage: trax_throughput.py LLNF_TRACK_BINARY SEQUENCE_FOLDER [--backend B] [--repeat N]

For each repetition: `track SEQ --stats` (its e2e_fps: frames over the wall time of the run,
decoding and init included) and a TraX session over pipes that sends the same frames as
file:// paths, one request at a time as the VOT toolkit does (frames over the time from the
`initialize` to the last `state`, decoding, init and the protocol included). Both also as
whole-process wall times. Prints the medians.
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def otb_init(seq):
    with open(os.path.join(seq, "groundtruth_rect.txt")) as f:
        v = [float(x) for x in f.readline().replace("\t", ",").replace(" ", ",").split(",") if x.strip()]
    return v[0] - 1, v[1] - 1, v[2], v[3]


def frames(seq):
    img = os.path.join(seq, "img")
    return [os.path.join(img, f) for f in sorted(os.listdir(img)) if f.endswith((".jpg", ".png"))]


def run_track(binary, seq, backend):
    stats = tempfile.mktemp(suffix=".json")
    t = time.perf_counter()
    subprocess.run(
        [binary, "track", seq, "--backend", backend, "-q", "-o", os.devnull, "--scores", os.devnull, "--stats", stats],
        check=True,
    )
    wall = time.perf_counter() - t
    with open(stats) as f:
        s = json.load(f)
    os.unlink(stats)
    return s["e2e_fps"], s["frames"] / wall


def run_trax(binary, seq, backend):
    fs = frames(seq)
    x, y, w, h = otb_init(seq)
    t0 = time.perf_counter()
    p = subprocess.Popen(
        [binary, "trax", "--backend", backend, "-q"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0
    )
    out = p.stdout
    hello = out.readline()
    assert hello.startswith(b"@@TRAX:hello"), hello
    t = time.perf_counter()
    p.stdin.write(f'@@TRAX:initialize "{x},{y},{w},{h}"\n'.encode())
    for f in fs:
        p.stdin.write(f'@@TRAX:frame "file://{os.path.abspath(f)}"\n'.encode())
        line = out.readline()
        assert line.startswith(b"@@TRAX:state"), line
    session = time.perf_counter() - t
    p.stdin.write(b"@@TRAX:quit\n")
    p.stdin.close()
    assert p.wait() == 0
    wall = time.perf_counter() - t0
    return len(fs) / session, len(fs) / wall


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        print(__doc__)
        sys.exit(2)
    binary, seq = args[0], args[1]
    backend = args[args.index("--backend") + 1] if "--backend" in args else "cpu"
    repeat = int(args[args.index("--repeat") + 1]) if "--repeat" in args else 5
    tr, tx = [], []
    for _ in range(repeat):
        tr.append(run_track(binary, seq, backend))
        tx.append(run_trax(binary, seq, backend))
    med = lambda v, i: statistics.median(r[i] for r in v)
    print(f"{os.path.basename(seq)}: {len(frames(seq))} frames, backend {backend}, median of {repeat}")
    print(f"  track: e2e {med(tr, 0):.0f} fps (run), {med(tr, 1):.0f} fps (process)")
    print(f"  trax:  e2e {med(tx, 0):.0f} fps (session), {med(tx, 1):.0f} fps (process)")
    print(f"  trax / track: {med(tx, 0) / med(tr, 0):.3f} (run), {med(tx, 1) / med(tr, 1):.3f} (process)")


if __name__ == "__main__":
    main()
