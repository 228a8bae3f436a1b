#!/usr/bin/env python3
"""The Python binding's costs, on real frames (default: ../shared/data/otb/BoBoT-ped-a and
Crossing), after `pip install .`:

1. per-frame overhead of a Python `Tracker.update` against the Rust `update` it wraps, on the
   same frames (the frames preloaded as numpy arrays; RGB, BGR and grey layouts);
2. two sequences tracked in two threads (the GIL released) against one after the other,
   as a ratio measured in the same run (both cut to the shorter one's length).

    python3 scripts/python_bench.py [SEQ_A SEQ_B] [--repeat 3]
"""

import argparse
import pathlib
import threading
import time

import numpy as np

import llnf_track

ROOT = pathlib.Path(__file__).resolve().parents[1]


def load(seq):
    files = sorted((seq / "img").glob("*.jpg"))
    frames = [llnf_track.load_frame(f) for f in files]
    line = (seq / "groundtruth_rect.txt").read_text().splitlines()[0]
    x, y, w, h = (float(v) for v in line.replace("\t", ",").split(","))
    return frames, (x - 1, y - 1, w, h)


def run(frames, box, **kw):
    t = llnf_track.Tracker(backend="cpu", **kw)
    t.init(frames[0], box)
    t0 = time.perf_counter()
    for f in frames[1:]:
        t.update(f)
    return time.perf_counter() - t0, t.update_seconds, t.updates


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("seqs", nargs="*", type=pathlib.Path,
                    default=[ROOT.parent / "shared/data/otb/BoBoT-ped-a",
                             ROOT.parent / "shared/data/otb/Crossing"])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    data = [load(s) for s in a.seqs[:2]]
    print(f"llnf_track {llnf_track.__version__}, CPU backend")
    for seq, (frames, box) in zip(a.seqs, data):
        layouts = {
            "rgb": (frames, {}),
            "bgr": ([np.ascontiguousarray(f[:, :, ::-1]) for f in frames], {"channel_order": "bgr"}),
            "grey": ([np.ascontiguousarray(f.mean(axis=2).astype(np.uint8)) for f in frames], {}),
        }
        h, w = frames[0].shape[:2]
        for name, (fr, kw) in layouts.items():
            best = None
            for _ in range(a.repeat):
                wall, rust, n = run(fr, box, **kw)
                per = (1e3 * wall / n, 1e3 * rust / n)
                best = per if best is None or per[0] < best[0] else best
            print(f"{seq.name} {w}x{h} {name:>4}: Python update {best[0]:.3f} ms, Rust update "
                  f"{best[1]:.3f} ms, overhead {1e3 * (best[0] - best[1]):.0f} us/frame "
                  f"({100 * (best[0] / best[1] - 1):.1f} %)")
    if len(data) == 2:
        # the same number of frames each, so that neither thread waits for the other
        n = min(len(d[0]) for d in data)
        data = [(frames[:n], box) for frames, box in data]
        print(f"two sequences, {n} frames each:")
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            for frames, box in data:
                run(frames, box)
            seq_s = time.perf_counter() - t0
            ths = [threading.Thread(target=run, args=d) for d in data]
            t0 = time.perf_counter()
            for t in ths:
                t.start()
            for t in ths:
                t.join()
            par_s = time.perf_counter() - t0
            print(f"  one after the other {seq_s:.3f} s, two threads {par_s:.3f} s "
                  f"-> {seq_s / par_s:.2f}x")


if __name__ == "__main__":
    main()
