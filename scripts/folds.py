#!/usr/bin/env python3
"""Runs of `llnf-track eval --json` on the two folds of the 13 annotated clips.

A threshold or weight is chosen on fold A and kept only where fold B and the 13 clips' mean
gain too, on OPE and SRE over seeds 0-4 (docs/results.md). For each run and protocol this
prints the mean IoU % over the 13 clips, over each fold, and the largest spread over seeds
of one clip; with two runs or more, each clip's mean [min-max over seeds] per run and its
change from the first run.

    scripts/folds.py base.json variant.json [more.json ...]
    scripts/folds.py --row NAME ope.json sre.json   # a row of `scripts/ablation.sh default`

Clips outside the 13 (the synthetic set, other folders) are listed but left out of the means.
"""
import json
import sys
from statistics import mean

FOLD_A = ("Crossing", "Girl", "Dog", "Skating2-1", "Vase", "UAV-person11", "Woman")
FOLD_B = ("BoBoT-ped-a", "VOT-bag", "Bolt2", "KiteSurf", "LaSOT-airplane-1-500", "Diving")


def load(path):
    """The run's IoU % per (protocol, clip), one value per run of the clip, and its flag counts."""
    try:
        with open(path) as f:
            d = json.load(f)
        per = {}
        for s in d["sequences"]:
            per.setdefault((s["protocol"], s["name"]), []).append(100 * s["mean_iou"])
        flags = d.get("failure_detection") or [{}]
    except (OSError, ValueError, KeyError, TypeError) as e:
        sys.exit(f"folds.py: {path}: not the JSON of `llnf-track eval --json` ({e})")
    return per, flags[0]


FLAG_KEYS = ("iou0_flagged_lost", "iou0_frames", "iou50_flagged_lost", "iou50_frames")


def flag_rates(*flags):
    """The shares (%) of the IoU-0 frames and of the IoU >= 0.5 frames flagged lost, pooled
    over the runs' `failure_detection` counts; None where a run has none."""
    if not all(all(k in f for k in FLAG_KEYS) for f in flags):
        return None
    n = {k: sum(f[k] for f in flags) for k in FLAG_KEYS}
    return (
        100 * n["iou0_flagged_lost"] / max(n["iou0_frames"], 1),
        100 * n["iou50_flagged_lost"] / max(n["iou50_frames"], 1),
    )


def fold_means(per, protocol):
    """The 13 clips' mean, fold A's, fold B's and the largest seed spread; None where a fold
    has a clip missing."""
    m = {c: v for (p, c), v in per.items() if p == protocol}
    if not all(c in m for c in FOLD_A + FOLD_B):
        return None
    clip = {c: mean(m[c]) for c in FOLD_A + FOLD_B}
    spread = max(max(m[c]) - min(m[c]) for c in FOLD_A + FOLD_B)
    return (
        mean(clip.values()),
        mean(clip[c] for c in FOLD_A),
        mean(clip[c] for c in FOLD_B),
        spread,
    )


def compare(paths):
    runs = [load(p) for p in paths]
    protocols = sorted({p for per, _ in runs for p, _ in per})
    for path, (per, flags) in zip(paths, runs):
        for protocol in protocols:
            f = fold_means(per, protocol)
            if f is None:
                print(f"{path}: {protocol}: not all of the 13 clips")
                continue
            print(
                f"{path}: {protocol} 13 clips {f[0]:.1f}  A {f[1]:.1f}  B {f[2]:.1f}"
                f"  largest seed spread {f[3]:.1f}"
            )
        rates = flag_rates(flags)
        if rates:
            print(f"{path}: IoU 0 flagged lost {rates[0]:.1f} %, IoU >= 0.5 flagged lost {rates[1]:.1f} %")
    if len(runs) < 2:
        return
    keys = sorted({k for per, _ in runs for k in per}, key=lambda k: (k[0], k[1] not in FOLD_A, k[1]))
    print()
    print("| protocol | clip | fold | " + " | ".join(paths) + " | change |")
    print("|---|---|---|" + "---:|" * (len(paths) + 1))
    for protocol, clip in keys:
        fold = "A" if clip in FOLD_A else "B" if clip in FOLD_B else ""
        cells, means = [], []
        for per, _ in runs:
            v = per.get((protocol, clip))
            if v:
                cells.append(f"{mean(v):.1f} [{min(v):.1f}-{max(v):.1f}]")
                means.append(mean(v))
            else:
                cells.append("")
                means.append(None)
        # one change per later run, blank where either run lacks the clip
        changes = [
            f"{round(m - means[0], 1) + 0.0:+.1f}" if m is not None and means[0] is not None else "·"
            for m in means[1:]
        ]
        print(f"| {protocol} | {clip} | {fold} | " + " | ".join(cells) + f" | {' '.join(changes)} |")


def row(name, ope, sre):
    """One row of the ablation table: OPE and SRE over the 13 and each fold, the found
    flag's rates pooled over both."""
    (o, fo), (s, fs) = load(ope), load(sre)
    cells = []
    for per, protocol in ((o, "ope"), (s, "sre")):
        f = fold_means(per, protocol)
        if f is None:
            sys.exit(f"folds.py: {ope if protocol == 'ope' else sre}: not all of the 13 clips")
        cells.append(f"{f[0]:.1f} | {f[1]:.1f} | {f[2]:.1f}")
    rates = flag_rates(fo, fs)
    if rates is None:
        sys.exit(f"folds.py: {ope} or {sre}: no `failure_detection` counts")
    print(f"| {name} | {cells[0]} | {cells[1]} | {rates[0]:.1f} | {rates[1]:.1f} |", flush=True)


def main(argv):
    if argv[:1] == ["--row"]:
        if len(argv) != 4:
            print("usage: scripts/folds.py --row NAME OPE.json SRE.json", file=sys.stderr)
            sys.exit(2)
        row(*argv[1:])
    elif argv and not argv[0].startswith("-"):
        compare(argv)
    else:
        print(__doc__.strip(), file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main(sys.argv[1:])
