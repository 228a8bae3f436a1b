"""scripts/folds.py, the fold rule's arithmetic, on made-up `eval --json` runs: each fold's
mean, the largest seed spread, the change per clip, the ablation row and its errors."""

import json
import subprocess
import sys

from conftest import ROOT

SCRIPT = ROOT / "scripts" / "folds.py"
FOLD_A = ["Crossing", "Girl", "Dog", "Skating2-1", "Vase", "UAV-person11", "Woman"]
FOLD_B = ["BoBoT-ped-a", "VOT-bag", "Bolt2", "KiteSurf", "LaSOT-airplane-1-500", "Diving"]
FLAGS = {"iou0_flagged_lost": 9, "iou0_frames": 10, "iou50_flagged_lost": 1, "iou50_frames": 100}


def run_json(tmp_path, name, iou, protocol="ope"):
    """A run where clip c scores iou(c) % at seed 0 and iou(c) + 2 % at seed 1."""
    seqs = [
        {"name": c, "protocol": protocol, "seed": s, "mean_iou": (iou(c) + 2 * s) / 100}
        for c in FOLD_A + FOLD_B
        for s in (0, 1)
    ]
    p = tmp_path / name
    p.write_text(json.dumps({"sequences": seqs, "failure_detection": [FLAGS]}))
    return p


def folds(*args):
    return subprocess.run(
        [sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True
    )


def test_fold_means_spread_and_change(tmp_path):
    base = run_json(tmp_path, "base.json", lambda c: 40 if c in FOLD_A else 60)
    var = run_json(tmp_path, "var.json", lambda c: 50 if c == "Woman" else (40 if c in FOLD_A else 60))
    r = folds(base, var)
    assert r.returncode == 0, r.stderr
    # seeds 0 and 1 score x and x + 2: the mean is x + 1, the spread 2
    assert "ope 13 clips 50.2  A 41.0  B 61.0  largest seed spread 2.0" in r.stdout
    # Woman +10 moves fold A by 10 / 7 and the 13 by 10 / 13
    assert "ope 13 clips 51.0  A 42.4  B 61.0" in r.stdout
    assert "IoU 0 flagged lost 90.0 %, IoU >= 0.5 flagged lost 1.0 %" in r.stdout
    assert "| ope | Woman | A | 41.0 [40.0-42.0] | 51.0 [50.0-52.0] | +10.0 |" in r.stdout
    assert "| ope | Diving | B | 61.0 [60.0-62.0] | 61.0 [60.0-62.0] | +0.0 |" in r.stdout


def test_ablation_row_pools_the_flag_over_both_protocols(tmp_path):
    ope = run_json(tmp_path, "ope.json", lambda c: 40 if c in FOLD_A else 60)
    sre = run_json(tmp_path, "sre.json", lambda c: 30 if c in FOLD_A else 50, "sre")
    r = folds("--row", "default", ope, sre)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "| default | 50.2 | 41.0 | 61.0 | 40.2 | 31.0 | 51.0 | 90.0 | 1.0 |"


def test_errors_name_the_file_and_usage_exits_2(tmp_path):
    assert folds().returncode == 2
    assert folds("--row", "x").returncode == 2
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    r = folds(bad)
    assert r.returncode == 1 and "bad.json" in r.stderr and "Traceback" not in r.stderr
    # a run of fewer clips than the 13 has no fold means: the row says which file
    few = tmp_path / "few.json"
    few.write_text(json.dumps({"sequences": [{"name": "Crossing", "protocol": "ope", "mean_iou": 0.5}],
                               "failure_detection": [FLAGS]}))
    r = folds("--row", "x", few, few)
    assert r.returncode == 1 and "few.json" in r.stderr and "not all of the 13 clips" in r.stderr
