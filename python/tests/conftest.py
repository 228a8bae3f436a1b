"""Shared fixtures: the real sequences of ../shared/data (SKIP without them, a failure under
LLNF_REQUIRE_DATA=1 as in CI) and the command-line binary the boxes are compared with."""

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _required(var):
    return os.environ.get(var) == "1"


def otb(name):
    p = ROOT.parent / "shared" / "data" / "otb" / name
    if (p / "img").is_dir():
        return p
    if _required("LLNF_REQUIRE_DATA"):
        pytest.fail(f"LLNF_REQUIRE_DATA=1 but {p} is missing")
    pytest.skip(f"{p} not found")


@pytest.fixture(scope="session")
def crossing():
    return otb("Crossing")


@pytest.fixture(scope="session")
def bobot():
    return otb("BoBoT-ped-a")


@pytest.fixture(scope="session")
def cli():
    """The llnf-track binary: $LLNF_TRACK_BIN, else target/release or target/debug."""
    env = os.environ.get("LLNF_TRACK_BIN")
    cands = [pathlib.Path(env)] if env else [
        ROOT / "target" / "release" / "llnf-track",
        ROOT / "target" / "debug" / "llnf-track",
    ]
    for c in cands:
        if c.is_file():
            return c
    found = shutil.which("llnf-track")
    if found:
        return pathlib.Path(found)
    pytest.fail(f"no llnf-track binary (tried {[str(c) for c in cands]}); cargo build --release")


def gt_boxes(seq, n=None):
    """The first `n` ground-truth boxes of an OTB folder, as written (1-based pixels)."""
    lines = (seq / "groundtruth_rect.txt").read_text().splitlines()[:n]
    return [tuple(float(v) for v in line.replace("\t", ",").split(",")) for line in lines]


def gt_box0(seq):
    """The first ground-truth box of an OTB folder, moved to 0-based pixels."""
    x, y, w, h = gt_boxes(seq, 1)[0]
    return (x - 1.0, y - 1.0, w, h)


def frames_of(seq, n=None):
    """The first `n` frames of an OTB folder (its JPEG or PNG files, by name)."""
    import llnf_track

    files = sorted(f for f in (seq / "img").iterdir() if f.suffix in (".jpg", ".png"))[:n]
    return [llnf_track.load_frame(f) for f in files]


def cli_run(cli, seq, tmp, *args):
    """`llnf-track eval SEQ --results DIR` on the CPU: its boxes at full precision (0-based,
    from the run record) and the eval JSON."""
    import json

    res = tmp / "res"
    out = subprocess.run(
        [str(cli), "eval", str(seq), "--backend", "cpu", "-q", "--results", str(res),
         "--json", str(tmp / "eval.json"), *args],
        capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    rec = json.loads((res / f"{seq.name}.run.json").read_text())
    boxes = np.array([[t["bbox"][k] for k in "xywh"] for t in rec["result"]["tracks"]],
                     dtype=np.float32)
    return boxes, json.loads((tmp / "eval.json").read_text())
