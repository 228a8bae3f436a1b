"""The got10k toolkit's own ExperimentOTB (its code, not ours) runs LLNFTracker on a folder
holding only Crossing, and its report's success score is the one `llnf-track eval` gives."""

import os

import pytest

# SKIP without the toolkit, except in CI (LLNF_REQUIRE_GOT10K=1), where it must be there
if os.environ.get("LLNF_REQUIRE_GOT10K") == "1":
    import got10k  # noqa: F401
else:
    pytest.importorskip("got10k")

os.environ.setdefault("MPLBACKEND", "Agg")


def test_experiment_otb_scores_as_eval(crossing, cli, tmp_path, monkeypatch):
    import got10k.experiments.otb as exp_otb
    from got10k.datasets import OTB
    from llnf_track.got10k import LLNFTracker

    from conftest import cli_run

    root = tmp_path / "OTB"
    root.mkdir()
    (root / "Crossing").symlink_to(crossing, target_is_directory=True)
    # ExperimentOTB always asks for the download of the whole of OTB: not here
    monkeypatch.setattr(exp_otb, "OTB", lambda root_dir, version, download=True: OTB(root_dir, version, download=False))
    e = exp_otb.ExperimentOTB(str(root), version=2015, result_dir=str(tmp_path / "results"),
                              report_dir=str(tmp_path / "reports"))
    assert e.dataset.seq_names == ["Crossing"]
    _, ev = cli_run(cli, crossing, tmp_path)
    auc = ev["sequences"][0]["auc"]
    # the toolkit's pixels (PIL's decoder): within 0.01 of llnf-track eval
    tracker = LLNFTracker(backend="cpu")
    e.run(tracker)
    ours = e.report([tracker.name])[tracker.name]["overall"]["success_score"]
    print(f"got10k success score {ours:.4f} (PIL's pixels), llnf-track eval AUC {auc:.4f}")
    assert abs(ours - auc) <= 0.01, (ours, auc)
    # the command line's decoder: its boxes exactly (1-based, as the annotation), its score
    same = LLNFTracker(name="LLNF-track-llnf-decoder", backend="cpu", decoder="llnf")
    e.run(same)
    s = e.report([same.name])[same.name]["overall"]["success_score"]
    import numpy as np

    rec = np.loadtxt(tmp_path / "results" / "OTB2015" / same.name / "Crossing.txt", delimiter=",")
    cli_boxes = np.loadtxt(tmp_path / "res" / "Crossing.txt", delimiter=",")
    assert np.abs(rec - cli_boxes).max() <= 0.0051
    assert abs(s - auc) < 1e-9, (s, auc)


def test_one_based_false_keeps_zero_based_boxes(crossing):
    """``one_based=False``: a 0-based dataset's box goes to the tracker as it is and the
    boxes come back 0-based, those of ``Tracker`` on the same pixels; the default
    (``one_based=True``) shifts by one pixel both ways."""
    import numpy as np

    import llnf_track
    from conftest import frames_of, gt_box0
    from llnf_track.got10k import LLNFTracker

    files = [str(f) for f in sorted((crossing / "img").glob("*.jpg"))[:30]]
    box0 = np.array(gt_box0(crossing))
    t = llnf_track.Tracker(backend="cpu")
    frames = frames_of(crossing, 30)
    t.init(frames[0], tuple(box0))
    want = np.array([box0] + [t.update(f)[1] for f in frames[1:]])
    zero, _ = LLNFTracker(backend="cpu", decoder="llnf", one_based=False).track(files, box0)
    np.testing.assert_array_equal(zero, want)
    one, _ = LLNFTracker(backend="cpu", decoder="llnf").track(files, box0 + [1, 1, 0, 0])
    np.testing.assert_allclose(one - [1, 1, 0, 0], want, rtol=0, atol=1e-9)
