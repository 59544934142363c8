"""Files written whole or not at all (solvers/files.py)."""
import os
import stat

import pytest

from gaitflow.solvers.files import atomic_path, atomic_write


def test_atomic_write_leaves_nothing_half_written(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("whole, from before")

    def crash(fh):
        fh.write("half of it")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(target, crash)
    assert target.read_text() == "whole, from before"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]   # no temporary file left
    atomic_write(target, lambda fh: fh.write("new"))
    assert target.read_text() == "new" and len(list(tmp_path.iterdir())) == 1


def test_atomic_path_keeps_the_suffix_and_renames_only_when_done(tmp_path):
    target = tmp_path / "run.mp4"
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".mp4" and tmp != target
        tmp.write_bytes(b"frames")           # a writer that is given a path (ffmpeg)
        assert not target.exists()           # nothing at the target until the block ends
    assert target.read_bytes() == b"frames" and not tmp.exists()
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask   # an ordinary file, not mkstemp's 0600
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt
    assert target.read_bytes() == b"frames" and [p.name for p in tmp_path.iterdir()] == ["run.mp4"]
