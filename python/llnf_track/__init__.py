"""llnf-track: a single-object video tracker with OpenCV's tracker interface.

>>> import llnf_track
>>> t = llnf_track.Tracker()                       # preset="default", backend="auto", seed=0
>>> t.init(frame, (x, y, w, h))                    # H×W×3 uint8 RGB; box 0-based, as OpenCV
>>> ok, box = t.update(next_frame)                 # t.score, t.found after each update

Boxes are ``(x, y, w, h)`` with the top-left corner in **0-based** pixels (OpenCV's
convention). The command line and OTB files are 1-based: subtract 1 from x and y of an OTB
box to pass it here. Frames from ``cv2`` are BGR: ``Tracker(channel_order="bgr")``;
``load_frame(path)`` reads a JPEG/PNG frame as the command line does, without Pillow or
OpenCV. ``MultiTracker``'s start frames are 0-based too (the command line's ``track
--targets`` frames are 1-based).
"""

from __future__ import annotations

import os
from typing import Iterable, Optional, Tuple

import numpy as np

from ._native import (
    MultiTracker,
    Tracker,
    __version__,
    config,
    derive_seed,
    load_frame,
    track_path,
)

__all__ = [
    "Tracker",
    "MultiTracker",
    "track",
    "config",
    "load_frame",
    "derive_seed",
    "__version__",
]

Box = Tuple[float, float, float, float]


def track(
    source,
    init: Optional[Box] = None,
    *,
    preset: str = "default",
    backend: str = "auto",
    seed: int = 0,
    channel_order: str = "rgb",
    **overrides,
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Track one target through a whole sequence.

    ``source`` is a path — a sequence folder (OTB, GOT-10k or BoBoT: ``init`` defaults to
    its first ground-truth box), a ``.y4m`` file or a video file (decoded by ffmpeg), read
    and decoded ahead on a thread — or any iterable of frames (numpy arrays, as
    ``Tracker.update`` takes them; ``init`` is then required).

    Returns ``(boxes, found, scores)``: an N×4 float64 array of 0-based ``(x, y, w, h)``
    boxes (frame 0 holds the initial box), N bools and N float32 confidences.
    """
    if isinstance(source, (str, bytes, os.PathLike)):
        if channel_order.lower() != "rgb":
            raise ValueError("channel_order applies to frames given as arrays, not to a path")
        return track_path(
            os.fsdecode(source), init, preset=preset, backend=backend, seed=seed, **overrides
        )
    if init is None:
        raise ValueError("track(frames, init=(x, y, w, h)): the first frame's box is needed")
    t = Tracker(
        preset=preset, backend=backend, seed=seed, channel_order=channel_order, **overrides
    )
    boxes, found, scores = [], [], []
    for k, frame in enumerate(source):
        if k == 0:
            t.init(frame, tuple(init))
            ok, box = True, t.bbox
        else:
            ok, box = t.update(frame)
        boxes.append(box)
        found.append(ok)
        scores.append(t.score)
    if not boxes:
        raise ValueError("track(): the iterable gave no frame")
    return (
        np.asarray(boxes, dtype=np.float64).reshape(-1, 4),
        np.asarray(found, dtype=bool),
        np.asarray(scores, dtype=np.float32),
    )
