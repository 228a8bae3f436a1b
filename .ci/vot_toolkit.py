#!/usr/bin/env python3
"""The VOT toolkit drives `llnf-track trax` end to end (run by .ci/run, in a venv with
vot-toolkit==0.9.0 vot-trax==4.0.2 attributee==0.1.9).

It writes a workspace from ../shared/data/otb/Crossing in VOT layout (sequences/list.txt,
sequences/Crossing/{sequence,groundtruth.txt,color/00000001.jpg...}), a stack with the
unsupervised experiment (OTB's one-pass) and the `trackers.ini` entry of docs/vot.md, runs
`vot evaluate` and `vot analysis --format json`, and checks, on the same frames:

- that the trajectory the toolkit recorded through `llnf-track trax` is `llnf-track eval`'s
  boxes (from its `--results` record) within 0.01 px on every frame;
- that the toolkit's accuracy is its own overlap (`vot.region.calculate_overlaps`, after
  the burn-in frame) of eval's boxes with the ground truth, within 0.002. That overlap is
  not OTB's IoU: the toolkit counts a rectangle's pixels inclusively (about w + 1 by h + 1),
  which on Crossing's 17 x 50 px walker reads 0.007 higher than eval's mean IoU (printed);
- that `llnf-track eval` on the VOT-layout folder gives exactly what it gives on the OTB
  folder.

Usage: vot_toolkit.py LLNF_TRACK_BINARY
Without the data it prints SKIP and exits 0, unless LLNF_REQUIRE_DATA=1 (CI): then it fails.
Any failure exits 1 with the reason on the last line.
"""

import atexit
import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CROSSING = os.path.join(ROOT, "..", "shared", "data", "otb", "Crossing")
# the toolkit's accuracy against its own overlap of eval's boxes (which the trajectory
# matches to 0.01 px)
TOLERANCE = 0.002
# the trajectory against eval's boxes, px (the --results record has 2 decimals)
BOX_TOLERANCE = 0.01


def fail(msg):
    print(f"vot_toolkit: FAIL: {msg}", flush=True)
    sys.exit(1)


def run(cmd, **kw):
    print("vot_toolkit: $", " ".join(cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, **kw)
    if r.returncode != 0:
        sys.stdout.write(r.stdout[-4000:])
        sys.stdout.write(r.stderr[-4000:])
        fail(f"{cmd[0]} {cmd[1]} exited {r.returncode}")
    return r


def write_vot_sequence(src, dst):
    """An OTB folder (img/NNNN.jpg, groundtruth_rect.txt 1-based) as a VOT sequence."""
    os.makedirs(os.path.join(dst, "color"))
    frames = sorted(glob.glob(os.path.join(src, "img", "*.jpg")))
    for i, f in enumerate(frames, 1):
        shutil.copy(f, os.path.join(dst, "color", f"{i:08d}.jpg"))
    lines = []
    with open(os.path.join(src, "groundtruth_rect.txt")) as gt:
        for line in gt:
            v = [float(x) for x in line.replace("\t", ",").replace(" ", ",").split(",") if x.strip()]
            if not v:
                continue
            # OTB 1-based -> VOT 0-based
            lines.append(f"{v[0] - 1:g},{v[1] - 1:g},{v[2]:g},{v[3]:g}")
    with open(os.path.join(dst, "groundtruth.txt"), "w") as out:
        out.write("\n".join(lines[: len(frames)]) + "\n")
    from PIL import Image

    w, h = Image.open(frames[0]).size
    with open(os.path.join(dst, "sequence"), "w") as out:
        out.write(
            f"channels.color=color/%08d.jpg\nformat=default\nfps=30\n"
            f"width={w}\nheight={h}\nlength={len(frames)}\nname={os.path.basename(dst)}\n"
        )
    return len(frames), (w, h)


STACK = """title: llnf-track CI (Crossing, one pass)
experiments:
  unsupervised:
    type: unsupervised
    repetitions: 1
    analyses:
      - type: average_accuracy
        name: accuracy
        burnin: 1
      - type: average_success_plot
        name: success
"""


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    binary = os.path.abspath(sys.argv[1])
    if not os.path.isdir(os.path.join(CROSSING, "img")):
        if os.environ.get("LLNF_REQUIRE_DATA") == "1":
            fail(f"LLNF_REQUIRE_DATA=1 but {CROSSING} is missing")
        print(f"SKIP vot_toolkit: {CROSSING} not found")
        return
    vot = os.path.join(os.path.dirname(sys.executable), "vot")
    ws = tempfile.mkdtemp(prefix="llnf-vot-")
    # removed however the check ends (fail() exits)
    atexit.register(shutil.rmtree, ws, True)
    run([vot, "initialize", "custom", "--workspace", ws])
    seq = os.path.join(ws, "sequences", "Crossing")
    n, bounds = write_vot_sequence(CROSSING, seq)
    with open(os.path.join(ws, "sequences", "list.txt"), "w") as f:
        f.write("Crossing\n")
    with open(os.path.join(ws, "stack.yaml"), "w") as f:
        f.write(STACK)
    # the trackers.ini entry of docs/vot.md, with this build's binary and the CPU backend
    with open(os.path.join(ws, "trackers.ini"), "w") as f:
        f.write(
            "[llnf]\nlabel = llnf-track\nprotocol = trax\n"
            f"command = {binary} trax --backend cpu --seed 0\n"
        )
    run([vot, "evaluate", "--workspace", ws, "llnf"])
    run([vot, "analysis", "--workspace", ws, "llnf", "--format", "json"])
    reports = sorted(glob.glob(os.path.join(ws, "analysis", "**", "*.json"), recursive=True))
    if not reports:
        fail(f"no JSON report under {ws}/analysis")
    with open(reports[-1]) as f:
        doc = json.load(f)
    # results.unsupervised.results[0]: the first analysis (accuracy), per tracker
    try:
        toolkit = float(doc["results"]["unsupervised"]["results"][0][0][0])
    except (KeyError, IndexError, TypeError, ValueError):
        fail(f"no accuracy at results.unsupervised.results[0] in {reports[-1]}: {json.dumps(doc)[:800]}")

    # llnf-track eval on the VOT folder (its VOT reader) and on the OTB folder, the latter
    # with its per-frame boxes recorded
    scores = {}
    record = os.path.join(ws, "eval-record")
    for name, path in [("vot", seq), ("otb", CROSSING)]:
        out = os.path.join(ws, f"eval-{name}.json")
        extra = ["--results", record] if name == "otb" else []
        run([binary, "eval", path, "--backend", "cpu", "--seed", "0", "--json", out, "-q", *extra])
        with open(out) as f:
            scores[name] = json.load(f)
    ious = {k: mean_iou(v) for k, v in scores.items()}
    if abs(ious["vot"] - ious["otb"]) > 1e-9:
        fail(f"eval differs between the VOT ({ious['vot']}) and OTB ({ious['otb']}) folders")
    # eval's boxes (OTB 1-based in the record) as the toolkit's 0-based rectangles
    from vot.region import Rectangle, calculate_overlaps
    from vot.region.io import read_trajectory

    boxes = [[float(v) for v in line.split(",")] for line in open(os.path.join(record, "Crossing.txt")) if line.strip()]
    boxes = [(x - 1.0, y - 1.0, w, h) for x, y, w, h in boxes]
    trajectories = glob.glob(os.path.join(ws, "results", "llnf", "unsupervised", "Crossing", "Crossing_001.*"))
    trajectories = [t for t in trajectories if not t.endswith(".value")]
    if len(trajectories) != 1:
        fail(f"expected one trajectory of the toolkit's run, found {trajectories}")
    traj = read_trajectory(trajectories[0])
    if len(traj) != len(boxes) or len(boxes) != n:
        fail(f"{len(traj)} frames in the toolkit's trajectory, {len(boxes)} in eval's, {n} in the sequence")
    worst = (0.0, 0)
    # frame 0 of an unsupervised trajectory is the initialisation marker
    for i, (r, b) in enumerate(zip(traj[1:], boxes[1:]), 1):
        if not hasattr(r, "width"):
            fail(f"frame {i}: the toolkit recorded {r}, not a rectangle")
        d = max(abs(r.x - b[0]), abs(r.y - b[1]), abs(r.width - b[2]), abs(r.height - b[3]))
        worst = max(worst, (d, i))
    if worst[0] > BOX_TOLERANCE:
        fail(f"frame {worst[1]}: the toolkit's box is {worst[0]:.3f} px from eval's")
    with open(os.path.join(seq, "groundtruth.txt")) as f:
        gt = [Rectangle(*[float(v) for v in line.split(",")]) for line in f if line.strip()]
    overlaps = calculate_overlaps([Rectangle(*b) for b in boxes[1:]], gt[1:], bounds)
    expected = sum(overlaps) / len(overlaps)
    print(
        f"vot_toolkit: Crossing ({n} frames): trajectory = eval's boxes within {worst[0]:.4f} px; "
        f"toolkit accuracy {toolkit:.4f}, the toolkit's overlap of eval's boxes {expected:.4f}; "
        f"eval's mean IoU {ious['otb']:.4f} (OTB's convention, first frame included)",
        flush=True,
    )
    if abs(toolkit - expected) > TOLERANCE:
        fail(f"toolkit accuracy {toolkit:.4f} vs its overlap of eval's boxes {expected:.4f}: more than {TOLERANCE} apart")
    print("vot_toolkit: ok")


def mean_iou(doc):
    """The mean IoU of the one run in an `llnf-track eval --json` file."""
    vals = [r["mean_iou"] for r in doc.get("sequences", [])]
    if len(vals) != 1:
        fail(f"expected one row with mean_iou in the eval JSON, found {len(vals)}: {json.dumps(doc)[:400]}")
    return float(vals[0])


if __name__ == "__main__":
    main()
