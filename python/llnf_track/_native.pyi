"""Type stubs of the compiled module (python/src/lib.rs)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

Box = Tuple[float, float, float, float]
Frame = npt.NDArray[np.uint8]

__version__: str

class Tracker:
    """A single-object tracker with OpenCV's interface; boxes ``(x, y, w, h)``, 0-based.

    ``overrides``: configuration fields (``llnf_track.config()`` lists them).
    ``channel_order="bgr"`` for frames from ``cv2``. Frames: H×W×3, H×W×4 or H×W uint8,
    C-contiguous, all of the first frame's size. ``ValueError`` for bad input,
    ``RuntimeError`` for a GPU failure or ``update`` before ``init``.
    """

    def __init__(
        self,
        preset: str = "default",
        backend: str = "auto",
        seed: int = 0,
        channel_order: str = "rgb",
        **overrides: Any,
    ) -> None: ...
    def init(self, frame: Frame, bbox: Box) -> None:
        """Learn the target from ``frame`` and its 0-based box."""
    def update(self, frame: Frame) -> Tuple[bool, Box]:
        """``(ok, box)``: ``ok`` False while the target is lost (the box is held)."""
    @property
    def score(self) -> Optional[float]:
        """The confidence of the last ``init``/``update``."""
    @property
    def found(self) -> Optional[bool]:
        """Whether the target was found in the last frame."""
    @property
    def bbox(self) -> Optional[Box]:
        """The last box, 0-based."""
    @property
    def backend(self) -> str:
        """``"cpu"`` or ``"gpu"`` once initialised."""
    @property
    def adapter(self) -> Optional[str]:
        """The GPU adapter's name, or None."""
    @property
    def update_seconds(self) -> float:
        """Seconds spent inside the Rust ``update`` so far."""
    @property
    def updates(self) -> int:
        """``update`` calls so far."""

class MultiTracker:
    """Many targets of one video: ``targets`` = ``[(id, start_frame, (x, y, w, h)), ...]``,
    each target its own tracker and derived seed (``derive_seed(seed, id)``).

    ``start_frame`` is **0-based** (0: the first frame given to ``step``) and the box is in
    0-based pixels, where the command line's ``track --targets`` file is 1-based in both:
    its line ``7,11,205,151,17,50`` is ``(7, 10, (204, 150, 17, 50))`` here.
    ``threads=0`` uses every core."""

    def __init__(
        self,
        targets: Sequence[Tuple[int, int, Box]],
        preset: str = "default",
        backend: str = "auto",
        seed: int = 0,
        threads: int = 0,
        channel_order: str = "rgb",
        **overrides: Any,
    ) -> None: ...
    def step(self, frame: Frame) -> List[Tuple[int, bool, Box, float]]:
        """Track every target into the next frame: ``[(id, found, box, score), ...]`` for
        the targets started so far (those starting on this frame included), boxes 0-based."""
    @property
    def failures(self) -> List[Tuple[int, int, str]]:
        """``(id, frame, message)`` of the targets that could not start."""
    @property
    def backend(self) -> str: ...
    @property
    def adapter(self) -> Optional[str]: ...

def track_path(
    path: Union[str, os.PathLike[str]],
    init: Optional[Box] = None,
    preset: str = "default",
    backend: str = "auto",
    seed: int = 0,
    **overrides: Any,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.float32]]:
    """A whole sequence from a path; see ``llnf_track.track``."""

def config(preset: str = "default", **overrides: Any) -> Dict[str, Dict[str, Any]]:
    """``{name: {"value", "stage", "range", "unit", "origin", "help"}}`` of a preset."""

def load_frame(path: Union[str, os.PathLike[str]]) -> npt.NDArray[np.uint8]:
    """A JPEG/PNG frame decoded as the command line decodes it: an H×W×3 RGB uint8 array
    (the same pixels, so the same boxes as ``llnf-track``), without Pillow or OpenCV."""

def derive_seed(seed: int, id: int) -> int:
    """The seed of target ``id`` in a multi-target run with ``seed``."""
