"""OCR character accuracy through Tesseract (§3.9: deblurring judged by a real OCR engine).

The thesis read its frames with Microsoft OneNote's OCR; here the engine is Tesseract
(Debian package ``tesseract-ocr``) through ``pytesseract`` (extra ``qcontrol[vision-ocr]``,
included in ``dev``). Where either is missing, :func:`unavailable_reason` says which, in one
line, and :func:`read_text` raises :class:`OCRUnavailableError` with that line — nothing
fails silently and nothing pretends to have read text.

Scoring (:func:`character_accuracy`): whitespace is ignored (OCR engines differ in how they
space words), the rest is compared case-sensitively; the characters recognised correctly
are the longest common subsequence of truth and reading (in order, so a character cannot be
credited twice), and the inaccurate ones are the reading's remaining characters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "CharacterAccuracy",
    "OCRUnavailableError",
    "character_accuracy",
    "ocr_accuracy",
    "read_text",
    "unavailable_reason",
]


class OCRUnavailableError(RuntimeError):
    """Tesseract or pytesseract is not installed; the message says which and how to fix it."""


def unavailable_reason() -> str | None:
    """``None`` when Tesseract can run, else one line saying what is missing.

    Examples
    --------
    >>> from eye_vision.ocr import unavailable_reason
    >>> reason = unavailable_reason()
    >>> reason is None or reason.startswith("OCR unavailable")
    True
    """
    try:
        import pytesseract
    except ImportError as exc:
        return f"OCR unavailable: pytesseract is not installed ({exc}); pip install 'qcontrol[vision-ocr]'"
    try:
        pytesseract.get_tesseract_version()
    except pytesseract.TesseractNotFoundError:
        return "OCR unavailable: the tesseract binary is not on PATH; apt-get install tesseract-ocr"
    return None


def _as_uint8(image: np.ndarray) -> np.ndarray:
    from eye_vision.image_files import as_uint8

    image = np.asarray(image)
    if image.ndim not in (2, 3) or image.size == 0:
        raise ValueError(f"image must be a non-empty (rows, cols[, 3]) array, got shape {image.shape}")
    return as_uint8(image)


def read_text(image: np.ndarray, *, page_segmentation: int = 6, language: str = "eng") -> str:
    """Text Tesseract reads in ``image`` (uint8, uint16, or float in [0, 1]).

    Parameters
    ----------
    image : ndarray
        ``(rows, cols[, 3])`` frame.
    page_segmentation : int
        Tesseract ``--psm`` mode; 6 (default) treats the image as one uniform block of text.
    language : str
        Tesseract language pack (``eng`` ships with ``tesseract-ocr``).

    Raises
    ------
    OCRUnavailableError
        When Tesseract or pytesseract is missing (message from :func:`unavailable_reason`).

    Examples
    --------
    >>> import numpy as np, cv2
    >>> from eye_vision.ocr import read_text, unavailable_reason
    >>> img = np.full((80, 400), 255, np.uint8)
    >>> _ = cv2.putText(img, "HELLO 42", (20, 55), cv2.FONT_HERSHEY_SIMPLEX, 1.5, 0, 3)
    >>> unavailable_reason() is not None or read_text(img) == "HELLO 42"
    True
    """
    reason = unavailable_reason()
    if reason is not None:
        raise OCRUnavailableError(reason)
    import pytesseract

    pixels = _as_uint8(image)
    text = pytesseract.image_to_string(pixels, lang=language, config=f"--psm {int(page_segmentation)}")
    return text.strip()


@dataclass(frozen=True)
class CharacterAccuracy:
    """How much of ``truth`` an OCR reading recovered (whitespace ignored).

    Attributes
    ----------
    truth, recognized : str
        Expected text and what the engine read.
    correct : int
        Characters of ``truth`` recovered in order (longest common subsequence).
    inaccurate : int
        Characters read that match nothing in ``truth`` (the thesis's "inaccurately
        recognized text", Figs 39b, 41b).
    total : int
        Non-whitespace characters in ``truth``.

    Examples
    --------
    >>> from eye_vision.ocr import CharacterAccuracy
    >>> CharacterAccuracy("AB", "A", correct=1, inaccurate=0, total=2).rate
    0.5
    """

    truth: str
    recognized: str
    correct: int
    inaccurate: int
    total: int

    @property
    def rate(self) -> float:
        """Recognition rate ``correct / total`` in [0, 1] (Fig 44)."""
        return self.correct / self.total


def _lcs_length(a: str, b: str) -> int:
    prev = [0] * (len(b) + 1)
    for ch in a:
        cur = [0]
        for j, other in enumerate(b):
            cur.append(prev[j] + 1 if ch == other else max(prev[j + 1], cur[j]))
        prev = cur
    return prev[-1]


def character_accuracy(recognized: str, truth: str) -> CharacterAccuracy:
    """Score an OCR reading against the true text.

    Examples
    --------
    >>> from eye_vision.ocr import character_accuracy
    >>> acc = character_accuracy("HELL0 W0RLD", "HELLO WORLD")    # two O's read as zeros
    >>> acc.correct, acc.inaccurate, acc.total, round(acc.rate, 3)
    (8, 2, 10, 0.8)
    """
    for name, value in (("recognized", recognized), ("truth", truth)):
        if not isinstance(value, str):
            raise TypeError(f"{name} must be a str, got {type(value).__name__}")
    t = "".join(truth.split())
    r = "".join(recognized.split())
    if not t:
        raise ValueError(f"truth={truth!r} must contain at least one non-whitespace character")
    correct = _lcs_length(t, r)
    return CharacterAccuracy(truth, recognized, correct, len(r) - correct, len(t))


def ocr_accuracy(image: np.ndarray, truth: str, *, page_segmentation: int = 6) -> CharacterAccuracy:
    """:func:`read_text` then :func:`character_accuracy`.

    Examples
    --------
    >>> import numpy as np, cv2
    >>> from eye_vision.ocr import ocr_accuracy, unavailable_reason
    >>> img = np.full((80, 400), 255, np.uint8)
    >>> _ = cv2.putText(img, "HELLO 42", (20, 55), cv2.FONT_HERSHEY_SIMPLEX, 1.5, 0, 3)
    >>> unavailable_reason() is not None or ocr_accuracy(img, "HELLO 42").rate == 1.0
    True
    """
    return character_accuracy(read_text(image, page_segmentation=page_segmentation), truth)
