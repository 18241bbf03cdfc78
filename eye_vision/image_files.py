"""Image and kernel files at the edge of the package (the CLI and the experiment writer).

Arrays in memory are RGB (as scikit-image and the rest of :mod:`eye_vision`); OpenCV's
files are BGR, so colour is swapped on the way in and out. Writes are atomic: the data go
to a temporary file beside the target, which is renamed over it only when complete, so a
failed or interrupted write leaves nothing half-written.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

import cv2
import numpy as np

__all__ = ["IMAGE_SUFFIXES", "as_uint8", "check_output_path", "kernel_picture", "read_image", "read_kernel",
           "write_image", "write_kernel"]

#: File types the image writers accept (OpenCV's lossless ones).
IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".bmp")


def check_output_path(path: str | os.PathLike, suffixes: tuple[str, ...], *, what: str = "-o") -> Path:
    """Validate an output file before any work: known suffix, existing writable directory.

    Examples
    --------
    >>> from eye_vision.image_files import check_output_path
    >>> check_output_path("out.png", (".png",)).name
    'out.png'
    >>> check_output_path("no/such/dir/out.png", (".png",))
    Traceback (most recent call last):
    ValueError: -o no/such/dir/out.png: directory no/such/dir does not exist
    """
    out = Path(path)
    if out.suffix.lower() not in suffixes:
        raise ValueError(f"{what} {out}: the file type must be one of {', '.join(suffixes)}")
    parent = out.parent
    if not parent.is_dir():
        raise ValueError(f"{what} {out}: directory {parent} does not exist")
    if out.is_dir():
        raise ValueError(f"{what} {out}: is a directory, not a file")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"{what} {out}: directory {parent} is not writable")
    return out


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Read an image file as ``(rows, cols)`` grey or ``(rows, cols, 3)`` RGB (uint8/uint16).

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` for one OpenCV
    cannot decode. An alpha channel is dropped.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from eye_vision.image_files import read_image, write_image
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = write_image(pathlib.Path(d) / "g.png", np.full((2, 3), 7, np.uint8))
    ...     read_image(path).tolist()
    [[7, 7, 7], [7, 7, 7]]
    >>> read_image("no-such-file.png")
    Traceback (most recent call last):
    FileNotFoundError: [Errno 2] No such file: 'no-such-file.png'
    """
    src = Path(path)
    if not src.is_file():
        raise FileNotFoundError(2, "No such file", str(src))
    image = cv2.imread(str(src), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError(f"{src}: not a readable image file (OpenCV cannot decode it)")
    if image.ndim == 3:
        image = image[..., :3]
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB) if image.shape[2] == 3 else image[..., 0]
    return image


def _umask() -> int:
    """The process umask, read without changing it (Linux: /proc; elsewhere set and restored)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _atomic(out: Path, write) -> None:
    """Write through a temporary file beside ``out``, then rename it over ``out``.

    The file gets the mode a plain write would give it: an existing file's, else
    ``0o666`` less the umask (``mkstemp`` alone would leave it ``0o600``).
    """
    try:
        fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=out.suffix)
    except OSError as error:   # name the output, not the temporary file the user never chose
        raise OSError(error.errno, error.strerror, str(out)) from None
    os.close(fd)
    try:
        os.chmod(tmp, stat.S_IMODE(out.stat().st_mode) if out.is_file() else 0o666 & ~_umask())
        write(tmp)
        os.replace(tmp, out)
    except BaseException as error:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(error, OSError) and error.filename == tmp:
            raise OSError(error.errno, error.strerror, str(out)) from None
        raise


def as_uint8(image: np.ndarray) -> np.ndarray:
    """8-bit copy of an image: uint8 as is, uint16 divided by 257 (full scale to full scale),
    float as intensities in [0, 1] (times 255, rounded, clipped).  The one conversion of the
    package (files, OCR, experiment pictures).

    Raises ``TypeError`` for any other dtype and ``ValueError`` for a NaN or infinite float.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.image_files import as_uint8
    >>> as_uint8(np.array([0.0, 0.5, 1.0, 1.7])).tolist(), as_uint8(np.array([257, 65535], np.uint16)).tolist()
    ([0, 128, 255, 255], [1, 255])
    """
    image = np.asarray(image)
    if image.dtype == np.uint8:
        return image
    if image.dtype == np.uint16:
        return np.rint(image / 257.0).astype(np.uint8)
    if np.issubdtype(image.dtype, np.floating):
        if not np.all(np.isfinite(image)):
            raise ValueError("image must be finite (it contains NaN or inf)")
        return np.clip(np.rint(image * 255.0), 0, 255).astype(np.uint8)
    raise TypeError(f"image dtype {image.dtype} must be uint8, uint16 or float in [0, 1]")


def write_image(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Write a uint8/uint16 image (or a float image in [0, 1], rounded to uint8) atomically.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from eye_vision.image_files import read_image, write_image
    >>> rgb = np.zeros((4, 5, 3), np.uint8); rgb[..., 0] = 200          # red
    >>> with tempfile.TemporaryDirectory() as d:
    ...     back = read_image(write_image(pathlib.Path(d) / "red.png", rgb))
    >>> back.shape, back[0, 0].tolist()
    ((4, 5, 3), [200, 0, 0])
    """
    out = Path(path)
    image = np.asarray(image)
    if image.dtype != np.uint16:
        image = as_uint8(image)
    pixels = cv2.cvtColor(image, cv2.COLOR_RGB2BGR) if image.ndim == 3 else image

    def write(tmp: str) -> None:
        if not cv2.imwrite(tmp, pixels):
            raise OSError(f"{out}: OpenCV could not write the image")

    _atomic(out, write)
    return out


def kernel_picture(kernel: np.ndarray, *, zoom: int = 1) -> np.ndarray:
    """A PSF as a uint8 picture: scaled so its peak is white, enlarged ``zoom`` times (nearest).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.image_files import kernel_picture
    >>> kernel_picture(np.array([[0.0, 0.25], [0.5, 0.25]]), zoom=2)[::2, ::2].tolist()
    [[0, 128], [255, 128]]
    """
    k = np.asarray(kernel, dtype=float)
    peak = float(k.max(initial=0.0))
    pic = np.zeros(k.shape, np.uint8) if peak <= 0 else np.rint(np.clip(k / peak, 0, 1) * 255).astype(np.uint8)
    return np.kron(pic, np.ones((zoom, zoom), np.uint8)) if zoom > 1 else pic


def write_kernel(path: str | os.PathLike, kernel: np.ndarray) -> Path:
    """``.npy``: the float64 kernel exactly; an image suffix: :func:`kernel_picture` of it.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from eye_vision.image_files import read_kernel, write_kernel
    >>> k = np.array([[0.0, 0.25, 0.75]])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     exact = read_kernel(write_kernel(pathlib.Path(d) / "k.npy", k))
    ...     picture = read_kernel(write_kernel(pathlib.Path(d) / "k.png", k))
    >>> exact.tolist(), picture.round(3).tolist()       # a picture keeps 8-bit levels only
    ([[0.0, 0.25, 0.75]], [[0.0, 0.25, 0.75]])
    """
    out = Path(path)
    if out.suffix.lower() == ".npy":
        _atomic(out, lambda tmp: np.save(tmp, np.asarray(kernel, dtype=np.float64), allow_pickle=False))
        return out
    return write_image(out, kernel_picture(kernel))


def read_kernel(path: str | os.PathLike) -> np.ndarray:
    """A PSF from ``.npy`` (as saved) or an image (grey levels, normalised to sum 1 here).

    Raises ``ValueError`` for a kernel that is not 2-D, not finite, negative or all zero.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from eye_vision.image_files import read_kernel
    >>> with tempfile.TemporaryDirectory() as d:
    ...     np.save(pathlib.Path(d) / "k.npy", np.array([[1.0, 3.0]]))
    ...     read_kernel(pathlib.Path(d) / "k.npy").tolist()              # normalised to sum 1
    [[0.25, 0.75]]
    """
    src = Path(path)
    if src.suffix.lower() == ".npy":
        if not src.is_file():
            raise FileNotFoundError(2, "No such file", str(src))
        try:
            kernel = np.load(src, allow_pickle=False)
        except (ValueError, OSError, EOFError) as exc:
            raise ValueError(f"{src}: not a readable .npy kernel ({exc})") from None
    else:
        kernel = read_image(src)
        if kernel.ndim == 3:
            kernel = cv2.cvtColor(kernel, cv2.COLOR_RGB2GRAY)
    if not np.issubdtype(kernel.dtype, np.number) or np.issubdtype(kernel.dtype, np.complexfloating):
        raise ValueError(f"{src}: kernel dtype {kernel.dtype} must be real (integer or float)")
    kernel = np.asarray(kernel, dtype=np.float64)
    if kernel.ndim != 2:
        raise ValueError(f"{src}: kernel must be 2-D, got shape {kernel.shape}")
    if not np.all(np.isfinite(kernel)) or np.any(kernel < 0) or not kernel.sum() > 0:
        raise ValueError(f"{src}: kernel must be finite, non-negative and not all zero")
    return kernel / kernel.sum()
