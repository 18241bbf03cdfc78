"""Scenes for the experiments: images shipped inside scikit-image plus synthetic printed text.

Nothing is downloaded: :func:`natural_scene` reads images bundled in ``skimage.data`` and
:func:`text_scene` draws text with OpenCV's Hershey fonts. A scene is larger than the VGA
frame so the rotating camera never sees past its edges (see :func:`eye_vision.render_view`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

import cv2
import numpy as np
from skimage import data

__all__ = ["OCR_TEXTS", "PRINT_SIZES", "natural_scene", "printed_page", "text_scene"]

#: The three printed texts of §3.9 (Fig 37): ten letters, ten digits, a 100-character sentence.
OCR_TEXTS: dict[str, str] = {
    "letters": "ABCDEFGHIJ",
    "digits": "0123456789",
    "sentence": ("The quick brown fox jumps over the lazy dog. Pack my box with five dozen liquor jugs, "
                 "said the eyes."),
}

#: Print sizes for :func:`text_scene`: (Hershey scale, stroke px, characters per line); capitals
#: are 12, 16 and 22 px tall.
PRINT_SIZES: dict[str, tuple[float, int, int]] = {
    "small": (0.45, 1, 50),
    "medium": (0.6, 1, 34),
    "large": (0.8, 2, 26),
}

_SCENES = {"astronaut": data.astronaut, "camera": data.camera, "coffee": data.coffee,
           "rocket": data.rocket, "hubble": data.hubble_deep_field}


def natural_scene(name: str = "astronaut", *, size: tuple[int, int] = (720, 880),
                  grey: bool = False) -> np.ndarray:
    """A bundled scikit-image picture resized (bicubic) to ``size = (rows, cols)``, uint8.

    Examples
    --------
    >>> from eye_vision.experiments.scenes import natural_scene
    >>> natural_scene("camera", size=(600, 800)).shape, natural_scene(grey=True).ndim
    ((600, 800), 2)
    """
    if name not in _SCENES:
        raise ValueError(f"name={name!r} must be one of {sorted(_SCENES)}")
    rows, cols = size
    image = cv2.resize(_SCENES[name](), (int(cols), int(rows)), interpolation=cv2.INTER_CUBIC)
    if grey and image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    return image


def text_scene(lines: Sequence[str], *, size: tuple[int, int] = (600, 800), scale: float = 0.8,
               thickness: int = 2, line_gap: float = 2.0) -> np.ndarray:
    """Black text on white paper, centred, uint8 grey ``(rows, cols)`` (Fig 36's printed page).

    Parameters
    ----------
    lines : sequence of str
        Text lines, drawn left-aligned as a block centred in the page.
    size : (rows, cols)
        Page size in pixels.
    scale, thickness : float, int
        Hershey simplex font scale and stroke width (0.8 / 2: 22-px capitals).
    line_gap : float
        Baseline spacing in cap heights.

    Examples
    --------
    >>> from eye_vision.experiments.scenes import text_scene
    >>> page = text_scene(["HELLO"], size=(100, 200))
    >>> page.shape, page.dtype, int(page.min()), int(page.max())
    ((100, 200), dtype('uint8'), 0, 255)
    """
    if not lines or not all(isinstance(s, str) and s for s in lines):
        raise ValueError(f"lines={lines!r} must be a non-empty sequence of non-empty strings")
    font = cv2.FONT_HERSHEY_SIMPLEX
    rows, cols = size
    sizes = [cv2.getTextSize(s, font, scale, thickness)[0] for s in lines]
    cap = max(h for _, h in sizes)
    width = max(w for w, _ in sizes)
    pitch = int(round(line_gap * cap))
    height = cap + pitch * (len(lines) - 1)
    if width >= cols or height >= rows:
        raise ValueError(f"text block {width}x{height} px does not fit the page size={size!r}")
    page = np.full((rows, cols), 255, np.uint8)
    left, top = (cols - width) // 2, (rows - height) // 2 + cap
    for i, line in enumerate(lines):
        cv2.putText(page, line, (left, top + i * pitch), font, scale, 0, thickness, cv2.LINE_AA)
    return page


def printed_page(text: str, print_size: str = "medium", *, size: tuple[int, int] = (600, 800)) -> np.ndarray:
    """``text`` word-wrapped and drawn at one of :data:`PRINT_SIZES` (see :func:`text_scene`).

    Examples
    --------
    >>> from eye_vision.experiments.scenes import OCR_TEXTS, printed_page
    >>> printed_page(OCR_TEXTS["sentence"], "small").shape
    (600, 800)
    """
    if print_size not in PRINT_SIZES:
        raise ValueError(f"print_size={print_size!r} must be one of {sorted(PRINT_SIZES)}")
    scale, thickness, width = PRINT_SIZES[print_size]
    return text_scene(textwrap.wrap(text, width), size=size, scale=scale, thickness=thickness)
