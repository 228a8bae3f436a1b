"""The got10k-toolkit adapter: ``LLNFTracker`` is a ``got10k.trackers.Tracker``, so it drops
into the toolkit's experiments (``ExperimentOTB``, ``ExperimentGOT10k``, ...)::

    from got10k.experiments import ExperimentOTB
    from llnf_track.got10k import LLNFTracker
    ExperimentOTB("data/OTB", version=2015).run(LLNFTracker())   # downloads OTB-2015 when missing

or on frames of any folder: ``LLNFTracker().track(img_files, first_box)`` (docs/python.md).

got10k hands the dataset's annotation over as it is (PIL images, boxes ``[x, y, w, h]``)
and scores the returned boxes against it, so the boxes stay in the dataset's convention:
``one_based=True`` (the default) for OTB's 1-based annotations — the box is moved to 0-based
pixels for the tracker and back — and ``one_based=False`` for 0-based datasets.

Pixels: the tracker tracks the PIL images got10k hands over (``decoder="pil"``, the
default). PIL's JPEG decoder (libjpeg) and llnf-track's differ by a few grey levels on some
pixels, so the boxes differ slightly from ``llnf-track eval``'s on the same folder (Crossing:
success 0.793 against 0.795). ``decoder="llnf"`` decodes a frame that comes straight from a
JPEG/PNG file (PIL opens lazily, so nothing is decoded twice) with llnf-track's decoder
instead, for the command line's boxes exactly.
"""

from __future__ import annotations

import numpy as np

try:
    from got10k.trackers import Tracker as _Got10kTracker
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError(
        "llnf_track.got10k needs the got10k toolkit: pip install got10k "
        "(with six, shapely, matplotlib, Pillow, fire, wget), or pip install '.[got10k]' "
        "in the llnf-track checkout"
    ) from e

from ._native import Tracker, load_frame


def _rgb(image, decoder: str) -> np.ndarray:
    path = getattr(image, "filename", None)
    if decoder == "llnf" and path and getattr(image, "format", None) in ("JPEG", "PNG"):
        return load_frame(path)
    if getattr(image, "mode", "RGB") != "RGB":
        image = image.convert("RGB")
    return np.ascontiguousarray(np.asarray(image, dtype=np.uint8))


class LLNFTracker(_Got10kTracker):
    """llnf-track in the got10k toolkit (``init(image, box)`` / ``update(image)`` on PIL
    images). ``preset``, ``backend``, ``seed`` and ``**overrides`` as for
    ``llnf_track.Tracker``; ``one_based`` and ``decoder`` as the module says."""

    def __init__(
        self,
        name: str = "LLNF-track",
        preset: str = "default",
        backend: str = "auto",
        seed: int = 0,
        one_based: bool = True,
        decoder: str = "pil",
        **overrides,
    ):
        if decoder not in ("llnf", "pil"):
            raise ValueError(f"decoder={decoder!r}: expected 'llnf' or 'pil'")
        super().__init__(name=name, is_deterministic=True)
        self._decoder = decoder
        self._args = dict(preset=preset, backend=backend, seed=seed, **overrides)
        self._shift = 1.0 if one_based else 0.0
        self._t = None

    def init(self, image, box):
        x, y, w, h = (float(v) for v in box)
        self._t = Tracker(**self._args)
        self._t.init(_rgb(image, self._decoder), (x - self._shift, y - self._shift, w, h))

    def update(self, image):
        _, (x, y, w, h) = self._t.update(_rgb(image, self._decoder))
        return np.array([x + self._shift, y + self._shift, w, h])
