"""eye_vision.ocr: real Tesseract on rendered text (skipped, with the reason, only where absent)."""

from __future__ import annotations

import itertools
import sys

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eye_vision import ocr
from eye_vision.experiments.scenes import OCR_TEXTS, PRINT_SIZES, printed_page

REASON = ocr.unavailable_reason()
needs_tesseract = pytest.mark.skipif(REASON is not None, reason=REASON or "")


def _brute_lcs(a: str, b: str) -> int:
    for k in range(min(len(a), len(b)), 0, -1):
        subs = {"".join(c) for c in itertools.combinations(a, k)}
        if any("".join(c) in subs for c in itertools.combinations(b, k)):
            return k
    return 0


@settings(max_examples=60, deadline=None)
@given(st.text("ab1 ", max_size=7), st.text("ab1 ", min_size=1, max_size=7).filter(str.strip))
def test_character_accuracy_counts_the_longest_common_subsequence(read, truth):
    acc = ocr.character_accuracy(read, truth)
    t, r = "".join(truth.split()), "".join(read.split())
    assert acc.correct == _brute_lcs(t, r)
    assert acc.total == len(t) and acc.inaccurate == len(r) - acc.correct
    assert 0.0 <= acc.rate <= 1.0


def test_character_accuracy_ignores_whitespace_and_is_case_sensitive():
    assert ocr.character_accuracy("AB\nC D", "ABCD").rate == 1.0
    acc = ocr.character_accuracy("abcd", "ABCD")
    assert acc.correct == 0 and acc.inaccurate == 4
    with pytest.raises(ValueError, match="truth=' ' must contain"):
        ocr.character_accuracy("x", " ")
    with pytest.raises(TypeError, match="recognized must be a str"):
        ocr.character_accuracy(None, "x")


def test_sentence_has_100_characters():
    assert len(OCR_TEXTS["sentence"]) == 100
    assert len(OCR_TEXTS["letters"]) == len(OCR_TEXTS["digits"]) == 10


@needs_tesseract
@pytest.mark.parametrize(("name", "print_size"), [("letters", "large"), ("digits", "large")] +
                         [("sentence", p) for p in sorted(PRINT_SIZES)])
def test_tesseract_reads_sharp_rendered_text(name, print_size):
    page = printed_page(OCR_TEXTS[name], print_size, size=(480, 640))
    acc = ocr.ocr_accuracy(page, OCR_TEXTS[name])
    assert acc.rate >= 0.95, acc.recognized
    assert acc.inaccurate <= 2, acc.recognized


@needs_tesseract
def test_tesseract_fails_on_strong_motion_blur_and_accepts_float_images():
    text = OCR_TEXTS["sentence"]
    page = printed_page(text, "large", size=(480, 640)).astype(np.float32) / 255.0
    blurred = cv2.blur(page, (15, 1))                       # 15-px horizontal box blur
    assert ocr.ocr_accuracy(blurred, text).rate < 0.5
    assert ocr.ocr_accuracy(page, text).rate >= 0.95


def test_missing_binary_is_reported_in_one_line(monkeypatch):
    pytesseract = pytest.importorskip("pytesseract")

    def missing():
        raise pytesseract.TesseractNotFoundError()

    monkeypatch.setattr(pytesseract, "get_tesseract_version", missing)
    reason = ocr.unavailable_reason()
    assert reason is not None and "\n" not in reason and "apt-get install tesseract-ocr" in reason
    with pytest.raises(ocr.OCRUnavailableError, match="tesseract binary is not on PATH"):
        ocr.read_text(np.zeros((10, 10), np.uint8))


def test_missing_pytesseract_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pytesseract", None)   # import pytesseract -> ImportError
    reason = ocr.unavailable_reason()
    assert reason is not None and "qcontrol[vision-ocr]" in reason and "\n" not in reason
    with pytest.raises(ocr.OCRUnavailableError, match="pytesseract is not installed"):
        ocr.ocr_accuracy(np.zeros((10, 10), np.uint8), "x")


def test_bad_images_are_refused():
    if REASON is not None:
        pytest.skip(REASON)
    with pytest.raises(TypeError, match="image dtype int32 must be uint8, uint16 or float"):
        ocr.read_text(np.zeros((10, 10), np.int32))
    with pytest.raises(ValueError, match="image must be finite"):
        ocr.read_text(np.full((10, 10), np.nan))
