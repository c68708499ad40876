"""Writes are atomic (a temporary file beside the target, then a rename) and give a file others can
read; a failed or interrupted write leaves the previous file whole and no temporary behind."""

from __future__ import annotations

import os
import stat

import pytest

from reactionless.planfile import atomic_write_bytes, read_plan
from robustness_cases import make_valid_plan


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_new_file_gets_the_umask_mode_not_0600(tmp_path):
    old = os.umask(0o022)
    try:
        path = make_valid_plan(tmp_path / "p.npz")
    finally:
        os.umask(old)
    assert mode(path) == 0o644  # readable by the colleagues it is handed to
    assert read_plan(path).meta["outcome"]["status"] == "failure"


def test_replacing_a_file_keeps_its_mode(tmp_path):
    path = tmp_path / "p.npz"
    path.write_bytes(b"old")
    path.chmod(0o640)
    atomic_write_bytes(path, lambda f: f.write(b"new"))
    assert path.read_bytes() == b"new" and mode(path) == 0o640


@pytest.mark.parametrize("exc", [OSError("disk full"), KeyboardInterrupt()])
def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, exc):
    path = tmp_path / "p.npz"
    path.write_bytes(b"old")

    def write(f):
        f.write(b"half")
        raise exc

    with pytest.raises(type(exc)):
        atomic_write_bytes(path, write)
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.npz"]


def test_unwritable_out_folder_is_refused_even_as_root(tmp_path, monkeypatch, capsys):
    """The writability probe (what root's permissions cannot show, a refused create can)."""
    import tempfile

    from reactionless.cli import main

    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    assert main(["plan", "--out", "p.npz", "--quiet"]) == 2
    assert (
        capsys.readouterr().err
        == "reactionless: error: --out 'p.npz': folder '.' is not writable\n"
    )
