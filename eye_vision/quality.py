"""Image-quality measures for deblurred frames, judged against a sharp reference.

* :func:`difference_value` — the thesis's difference metric (§3.5.2, eqs 14–15): grey
  conversion, translation found by pattern matching, 10 % border trim, mean absolute
  difference; :func:`normalized_differences` divides a set of them by a reference method's
  (step 8).
* :func:`psnr` and :func:`ssim` — thin wrappers of :mod:`skimage.metrics` (not re-written)
  with this package's data-range and border-trim conventions.
* :func:`gradient_profile` and :func:`mean_peak_gradient` — absolute horizontal gradients
  along a line (Fig 89) and the mean of their peaks over the whole image (Table 17).
* :func:`evaluate` — every metric at once, as a :class:`QualityReport`.

Conventions: images are ``(rows, cols)`` or ``(rows, cols, 3)``; intensities stay in the
input's own units (uint8: grey levels 0–255; float: as given), so the thesis's figures
(e.g. Table 17's 231 grey levels per pixel) compare directly; colour becomes grey with the
ITU-R BT.601 weights of MATLAB's ``rgb2gray`` (0.299, 0.587, 0.114), which the thesis used.
OCR accuracy lives in :mod:`eye_vision.ocr`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.signal import find_peaks
from skimage import metrics as _skm

__all__ = [
    "DifferenceResult",
    "QualityReport",
    "difference_value",
    "evaluate",
    "gradient_profile",
    "grey",
    "mean_peak_gradient",
    "normalized_differences",
    "psnr",
    "ssim",
]

_BT601 = np.array([0.299, 0.587, 0.114])


def _check_image(name: str, image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] not in (1, 3)):
        raise ValueError(f"{name} must be (rows, cols) or (rows, cols, 3), got shape {image.shape}")
    if image.size == 0:
        raise ValueError(f"{name} must not be empty, got shape {image.shape}")
    if not (np.issubdtype(image.dtype, np.integer) or np.issubdtype(image.dtype, np.floating)):
        raise TypeError(f"{name} must have an integer or float dtype, got {image.dtype}")
    if np.issubdtype(image.dtype, np.floating) and not np.all(np.isfinite(image)):
        raise ValueError(f"{name} must be finite (it contains NaN or inf)")
    return image


def _check_pair(image: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    image, reference = _check_image("image", image), _check_image("reference", reference)
    if image.shape != reference.shape:
        raise ValueError(f"image shape {image.shape} must equal reference shape {reference.shape}")
    return image, reference


def _default_range(image: np.ndarray, data_range: float | None) -> float:
    if data_range is not None:
        if not (np.isfinite(data_range) and data_range > 0):
            raise ValueError(f"data_range={data_range!r} must be a positive number")
        return float(data_range)
    if np.issubdtype(image.dtype, np.integer):
        info = np.iinfo(image.dtype)
        return float(info.max - info.min)
    return 1.0


def _trim(image: np.ndarray, trim: float) -> np.ndarray:
    if not 0.0 <= trim < 0.5:
        raise ValueError(f"trim={trim!r} must be a fraction in [0, 0.5)")
    r, c = int(trim * image.shape[0]), int(trim * image.shape[1])
    return image[r:image.shape[0] - r, c:image.shape[1] - c]


def grey(image: np.ndarray) -> np.ndarray:
    """Grey-level float64 image in the input's units (BT.601 weights for colour).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.quality import grey
    >>> grey(np.full((1, 1, 3), [100, 200, 50], dtype=np.uint8)).item()   # .299·100 + .587·200 + .114·50
    153.0
    """
    image = _check_image("image", image)
    if image.ndim == 2:
        return image.astype(np.float64)
    if image.shape[2] == 1:
        return image[..., 0].astype(np.float64)
    return image.astype(np.float64) @ _BT601


@dataclass(frozen=True)
class DifferenceResult:
    """The thesis's difference value (eq 15) and how it was obtained.

    Attributes
    ----------
    value : float
        Mean absolute grey difference over the trimmed region, in the input's units.
    shift : (int, int)
        ``(rows, cols)`` translation found by pattern matching: ``image[i, j]`` was compared
        with ``reference[i + rows, j + cols]``.
    region : (int, int)
        ``(rows, cols)`` size of the evaluated (trimmed) region, ``m × n`` of eq 15.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.quality import difference_value
    >>> difference_value(np.full((20, 20), 3.0), np.zeros((20, 20)))
    DifferenceResult(value=3.0, shift=(0, 0), region=(16, 16))
    """

    value: float
    shift: tuple[int, int]
    region: tuple[int, int]


def difference_value(image: np.ndarray, reference: np.ndarray, *, trim: float = 0.1,
                     align: bool = True) -> DifferenceResult:
    """Thesis difference metric of a deblurred ``image`` against a clean ``reference``.

    Steps of §3.5.2: both images to grey; pattern matching (normalised cross-correlation,
    :func:`cv2.matchTemplate`) finds the whole-pixel translation of the reference that best
    matches the image, searched within the trimmed border so the translated reference
    covers the evaluated region; eq 14 ``I_diff = |I_clean − I_deblurred|``; the border
    (``trim`` of each side, 10 %) is discarded; eq 15 averages ``I_diff`` over the
    remaining ``m × n`` pixels. Lower is better; compare methods with
    :func:`normalized_differences` (step 8).

    Parameters
    ----------
    image, reference : ndarray
        ``(rows, cols[, 3])`` images of equal shape.
    trim : float
        Fraction of the height and width removed at each border (default 0.1).
    align : bool
        Search the translation (default); ``False`` compares the images as they lie.

    Examples
    --------
    >>> import numpy as np
    >>> from skimage import data
    >>> from eye_vision.quality import difference_value
    >>> clean = data.camera()
    >>> moved = np.zeros_like(clean); moved[:, :-7] = clean[:, 7:]   # content 7 px to the left
    >>> res = difference_value(moved, clean)
    >>> res.shift, res.value, res.region
    ((0, 7), 0.0, (410, 410))
    >>> round(difference_value(moved, clean, align=False).value, 2)
    17.78
    """
    image, reference = _check_pair(image, reference)
    if not 0.0 <= trim < 0.5:
        raise ValueError(f"trim={trim!r} must be a fraction in [0, 0.5)")
    a, b = grey(image), grey(reference)
    rows, cols = a.shape
    mr, mc = int(trim * rows), int(trim * cols)
    dr = dc = 0
    if align and (mr or mc):
        template = a[mr:rows - mr, mc:cols - mc].astype(np.float32)
        score = cv2.matchTemplate(b.astype(np.float32), template, cv2.TM_CCOEFF_NORMED)
        score = np.nan_to_num(score, nan=-np.inf)  # flat windows have no defined correlation
        best_r, best_c = np.unravel_index(int(np.argmax(score)), score.shape)
        best = score[best_r, best_c]
        # a flat template matches nothing in particular, and a tie keeps the images as they lie
        if np.ptp(template) > 0 and np.isfinite(best) and not score[mr, mc] >= best - 1e-6:
            dr, dc = int(best_r) - mr, int(best_c) - mc
    window = a[mr:rows - mr, mc:cols - mc]
    clean = b[mr + dr:rows - mr + dr, mc + dc:cols - mc + dc]
    diff = np.abs(clean - window)                        # eq 14
    value = float(diff.sum() / diff.size)                # eq 15: Σ I_diff / (m × n)
    return DifferenceResult(value, (dr, dc), window.shape)


def normalized_differences(values: Mapping[str, float], reference_method: str) -> dict[str, float]:
    """Step 8 of §3.5.2: every method's difference value divided by ``reference_method``'s.

    Examples
    --------
    >>> from eye_vision.quality import normalized_differences
    >>> normalized_differences({"wiener": 6.0, "blurry": 12.0}, "wiener")
    {'wiener': 1.0, 'blurry': 2.0}
    """
    if reference_method not in values:
        raise ValueError(f"reference_method={reference_method!r} must be one of {sorted(values)}")
    base = float(values[reference_method])
    if not base > 0:
        raise ValueError(f"the difference value of {reference_method!r} is {base!r}; it must be > 0 "
                         "to normalise by it")
    return {name: float(v) / base for name, v in values.items()}


def psnr(image: np.ndarray, reference: np.ndarray, *, data_range: float | None = None,
         trim: float = 0.0) -> float:
    """Peak signal-to-noise ratio in dB (:func:`skimage.metrics.peak_signal_noise_ratio`).

    Parameters
    ----------
    image, reference : ndarray
        Equal shapes; ``reference`` is the sharp ground truth.
    data_range : float or None
        Peak-to-peak range; default the integer dtype's full range (uint8: 255), 1.0 for floats.
    trim : float
        Fraction of each border left out (default 0: the whole frame).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.quality import psnr
    >>> ref = np.zeros((8, 8)); noisy = ref + 0.1        # MSE 0.01 on a range of 1
    >>> round(psnr(noisy, ref), 6)                       # 10 log10(1 / 0.01)
    20.0
    """
    image, reference = _check_pair(image, reference)
    rng = _default_range(reference, data_range)
    a, b = _trim(image, trim).astype(np.float64), _trim(reference, trim).astype(np.float64)
    if np.array_equal(a, b):
        return float("inf")  # zero error: skimage would divide by zero (with a warning)
    return float(_skm.peak_signal_noise_ratio(b, a, data_range=rng))


def ssim(image: np.ndarray, reference: np.ndarray, *, data_range: float | None = None,
         trim: float = 0.0) -> float:
    """Structural similarity (:func:`skimage.metrics.structural_similarity`), colour per channel.

    Same ``data_range`` and ``trim`` conventions as :func:`psnr`; 1.0 for identical images.

    Examples
    --------
    >>> from skimage import data
    >>> from eye_vision.quality import ssim
    >>> ssim(data.camera(), data.camera())
    1.0
    """
    image, reference = _check_pair(image, reference)
    rng = _default_range(reference, data_range)
    a, b = _trim(image, trim).astype(np.float64), _trim(reference, trim).astype(np.float64)
    channel_axis = -1 if a.ndim == 3 else None
    return float(_skm.structural_similarity(b, a, data_range=rng, channel_axis=channel_axis))


def gradient_profile(image: np.ndarray, *, row: int | None = None) -> np.ndarray:
    """Absolute horizontal grey gradient along one row (Fig 89), length ``cols − 1``.

    ``row`` defaults to the middle row. Forward differences ``|I[r, j+1] − I[r, j]|``.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.quality import gradient_profile
    >>> gradient_profile(np.array([[0, 0, 255, 255, 0]], dtype=np.uint8)).tolist()
    [0.0, 255.0, 0.0, 255.0]
    """
    g = grey(image)
    r = g.shape[0] // 2 if row is None else row
    if isinstance(r, bool) or not -g.shape[0] <= int(r) < g.shape[0]:
        raise ValueError(f"row={row!r} must index one of the image's {g.shape[0]} rows")
    return np.abs(np.diff(g[int(r)]))


def mean_peak_gradient(image: np.ndarray, *, prominence: float = 0.25) -> float:
    """Mean of the peaks of the absolute horizontal gradient over every row (Table 17).

    Each row's ``|∂I/∂col|`` (:func:`gradient_profile`) has its local maxima found by
    :func:`scipy.signal.find_peaks`; those whose prominence is at least ``prominence``
    times the image's largest absolute gradient count as edge peaks (noise ripples do
    not), and their heights are averaged over the whole image. A sharp edge gives one
    tall peak; blur spreads it into a lower, wider one, so the mean falls.

    Parameters
    ----------
    image : ndarray
        ``(rows, cols[, 3])``; units of the input (uint8: grey levels per pixel).
    prominence : float
        Relative prominence threshold in (0, 1] (default 0.25).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.quality import mean_peak_gradient
    >>> bars = np.tile(np.repeat([0, 200], 8), (4, 4)).astype(np.uint8)   # vertical bars
    >>> mean_peak_gradient(bars)
    200.0
    >>> smooth = np.tile(np.convolve(np.repeat([0, 200] * 4, 8), np.ones(4) / 4, "same"), (4, 1))
    >>> mean_peak_gradient(smooth)          # a 4-px ramp per edge: 50 per pixel
    50.0
    """
    if not 0.0 < prominence <= 1.0:
        raise ValueError(f"prominence={prominence!r} must be in (0, 1]")
    g = np.abs(np.diff(grey(image), axis=1))
    top = float(g.max(initial=0.0))
    if top == 0.0:
        return 0.0
    padded = np.pad(g, ((0, 0), (1, 1)))  # edges at the first/last column still form peaks
    heights = [padded[r, find_peaks(padded[r], prominence=prominence * top)[0]] for r in range(g.shape[0])]
    peaks = np.concatenate(heights)
    return float(peaks.mean()) if peaks.size else 0.0


@dataclass(frozen=True)
class QualityReport:
    """Every quality metric of one image against its reference (see :func:`evaluate`).

    Attributes
    ----------
    psnr_db, ssim : float
        Whole-frame PSNR (dB) and SSIM.
    difference : DifferenceResult
        Thesis metric (eqs 14–15) with its alignment shift.
    mean_peak_gradient, reference_mean_peak_gradient : float
        Table 17's figure for the image and for the reference.

    Examples
    --------
    >>> from skimage import data
    >>> from eye_vision.quality import evaluate
    >>> evaluate(data.camera()[::4, ::4], data.camera()[::4, ::4]).psnr_db
    inf
    """

    psnr_db: float
    ssim: float
    difference: DifferenceResult
    mean_peak_gradient: float
    reference_mean_peak_gradient: float

    def lines(self) -> list[str]:
        """Human-readable summary, one metric per line.

        Examples
        --------
        >>> import cv2
        >>> from skimage import data
        >>> from eye_vision.quality import evaluate
        >>> ref = data.camera()[::4, ::4]
        >>> print(evaluate(cv2.blur(ref, (5, 1)), ref).lines()[0])
        psnr: 22.57 dB
        """
        d = self.difference
        return [
            f"psnr: {self.psnr_db:.2f} dB",
            f"ssim: {self.ssim:.4f}",
            f"difference value (eqs 14-15): {d.value:.4f} (shift {d.shift[0]:+d} rows "
            f"{d.shift[1]:+d} cols, {d.region[0]}x{d.region[1]} px after 10% trim)",
            f"mean peak gradient (Table 17): {self.mean_peak_gradient:.2f} "
            f"(reference {self.reference_mean_peak_gradient:.2f})",
        ]


def evaluate(image: np.ndarray, reference: np.ndarray, *, data_range: float | None = None) -> QualityReport:
    """All metrics of ``image`` against the sharp ``reference``.

    Examples
    --------
    >>> from skimage import data
    >>> from eye_vision.quality import evaluate
    >>> rep = evaluate(data.camera(), data.camera())
    >>> rep.ssim, rep.difference.value, rep.mean_peak_gradient == rep.reference_mean_peak_gradient
    (1.0, 0.0, True)
    """
    image, reference = _check_pair(image, reference)
    return QualityReport(
        psnr_db=psnr(image, reference, data_range=data_range),
        ssim=ssim(image, reference, data_range=data_range),
        difference=difference_value(image, reference),
        mean_peak_gradient=mean_peak_gradient(image),
        reference_mean_peak_gradient=mean_peak_gradient(reference),
    )
