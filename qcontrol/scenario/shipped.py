"""Where the scenarios shipped with the package live (repository or installed wheel)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["shipped_scenarios", "shipped_scenarios_dir"]


def shipped_scenarios_dir() -> Path:
    """Folder of the shipped scenario files.

    In a wheel they are installed as ``qcontrol/_shipped_scenarios``; in a source
    checkout (editable install) they are the repository's top-level ``scenarios/``.

    Examples
    --------
    >>> from qcontrol.scenario import shipped_scenarios_dir
    >>> (shipped_scenarios_dir() / "step_fig9.yaml").is_file()
    True
    """
    package = Path(__file__).resolve().parent.parent
    for candidate in (package / "_shipped_scenarios", package.parent / "scenarios"):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(
        "the shipped scenarios were not found next to the qcontrol package; reinstall it "
        "or pass --scenarios DIR"
    )


def shipped_scenarios() -> dict[str, Path]:
    """Mapping of scenario name (file stem) to path, sorted by name.

    Examples
    --------
    >>> from qcontrol.scenario import shipped_scenarios
    >>> "step_fig9" in shipped_scenarios()
    True
    """
    folder = shipped_scenarios_dir()
    return {path.stem: path for path in sorted(folder.glob("*.yaml"))}
