"""qcontrol.files.write_whole: whole files, the partial one removed, modes as a plain write."""

from __future__ import annotations

import os
import stat

import pytest

from qcontrol.files import write_whole


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("umask", [0o077, 0o022, 0o002])
def test_a_new_file_gets_the_mode_the_umask_gives(tmp_path, umask):
    old = os.umask(umask)
    try:
        path = write_whole(tmp_path / "a.txt", lambda p: p.write_text("x"))
    finally:
        os.umask(old)
    assert mode(path) == 0o666 & ~umask


@pytest.mark.parametrize("existing", [0o600, 0o640, 0o664])
def test_an_existing_file_keeps_its_mode(tmp_path, existing):
    # as `open(path, "w")` would: the replaced file had the new file's mode (a 0600 file
    # the user had made private became 0644)
    target = tmp_path / "a.txt"
    target.write_text("old")
    target.chmod(existing)
    write_whole(target, lambda p: p.write_text("new"))
    assert target.read_text() == "new" and mode(target) == existing


@pytest.mark.parametrize("error", [KeyboardInterrupt, OSError, ValueError])
def test_an_exception_half_way_leaves_the_old_file_and_no_partial(tmp_path, error):
    target = tmp_path / "a.txt"
    target.write_text("old")

    def broken(p):
        p.write_text("half")
        raise error("stop")

    with pytest.raises(error):
        write_whole(target, broken)
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"] and target.read_text() == "old"
