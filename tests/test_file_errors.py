"""Errors about a user's file name the file (issue 9, item 11)."""

from __future__ import annotations

import pytest

import qcontrol as qc
from eye_vision.cli import main as vision_main
from qcontrol.cli import main

BINARY = bytes([0xA6, 0x89, 0x00, 0xFF]) * 16


@pytest.fixture
def files(tmp_path):
    binary = tmp_path / "blob.bin"
    binary.write_bytes(BINARY)
    good = tmp_path / "good.json"
    good.write_text(qc.Timeline.step(0, 4, exposures=[(0.0, 0.01)]).to_json(), encoding="utf-8")
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{not json", encoding="utf-8")
    unordered = tmp_path / "unordered.json"
    unordered.write_text('{"format": "qcontrol.timeline/1", "events": [{"t": 0.02, "delta": 1},'
                         ' {"t": 0.01, "delta": 1}]}', encoding="utf-8")
    return {"binary": binary, "good": good, "bad_json": bad_json, "unordered": unordered}


def _one_error_line(capsys, prog: str) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: error: "), lines
    return lines[0]


@pytest.mark.parametrize("argv", [
    ["simulate", "{binary}"], ["sensitivity", "{binary}"], ["export", "{binary}"],
    ["compare", "{binary}"], ["design", "{binary}", "-o", "{tmp}/out"],
    ["simulate", "{good}", "--plant", "{binary}"], ["export", "{good}", "--plant", "{binary}"],
    ["send", "{binary}", "--port", "loop://"],
])
def test_a_binary_file_is_named(files, tmp_path, capsys, argv):
    argv = [a.format(tmp=tmp_path, **files) for a in argv]
    assert main(argv) == 2
    line = _one_error_line(capsys, "qcontrol")
    assert str(files["binary"]) in line and "not a text" in line and "codec" not in line


@pytest.mark.parametrize("command", ["simulate", "sensitivity", "export"])
@pytest.mark.parametrize("kind", ["bad_json", "unordered"])
def test_timeline_errors_name_the_file(files, capsys, command, kind):
    assert main([command, str(files[kind])]) == 2
    assert str(files[kind]) in _one_error_line(capsys, "qcontrol")


@pytest.mark.parametrize("kind", ["bad_json", "unordered", "binary"])
def test_eye_vision_timeline_errors_name_the_file(files, capsys, kind):
    assert vision_main(["motion", str(files[kind]), "--exposure", "0", "0.01"]) == 2
    assert str(files[kind]) in _one_error_line(capsys, "eye-vision")
