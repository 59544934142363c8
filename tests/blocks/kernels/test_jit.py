"""The compiled kernels' cache set-up (blocks/kernels/jit.py): one cache per version of
the kernels' sources, whoever sets NUMBA_CACHE_DIR."""
import os
import subprocess
import sys

from gaitflow.blocks.kernels import jit


def test_the_fingerprint_follows_the_contents_not_sizes_or_mtimes(tmp_path):
    old, new, again = (tmp_path / name for name in ("old", "new", "again"))
    for folder, text in ((old, "K = 1.0\n"), (new, "K = 2.0\n"), (again, "K = 1.0\n")):
        folder.mkdir()
        (folder / "kernel.py").write_text(text)
        os.utime(folder / "kernel.py", ns=(10**18, 10**18))   # same size, same mtime
    os.utime(again / "kernel.py", ns=(2 * 10**18, 2 * 10**18))
    assert jit.kernels_fingerprint(old) != jit.kernels_fingerprint(new)
    assert jit.kernels_fingerprint(old) == jit.kernels_fingerprint(again)
    (again / "other.py").write_text("")
    assert jit.kernels_fingerprint(old) != jit.kernels_fingerprint(again)


def _child_cache_dir(env):
    script = "from gaitflow.blocks.kernels import jit; print(jit.cache_dir())"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_a_child_does_not_take_the_parents_cache_dir_for_the_users(tmp_path):
    """A NUMBA_CACHE_DIR that jit.py set (and a child inherits, e.g. another checkout's
    interpreter run by ``benchmarks/dog.py --versus``) keeps its root but not its
    fingerprint; one the user set gets this version's fingerprint under it."""
    fingerprint = jit.kernels_fingerprint()
    env = {k: v for k, v in os.environ.items() if "NUMBA_CACHE" not in k}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    inherited = dict(env, NUMBA_CACHE_DIR=str(tmp_path / "root" / "another_version"),
                     GAITFLOW_NUMBA_CACHE_DIR=str(tmp_path / "root" / "another_version"),
                     GAITFLOW_NUMBA_CACHE_ROOT=str(tmp_path / "root"))
    assert _child_cache_dir(inherited) == str(tmp_path / "root" / fingerprint)
    users = dict(env, NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    assert _child_cache_dir(users) == str(tmp_path / "mine" / fingerprint)
    assert _child_cache_dir(env) == str(tmp_path / "xdg" / "gaitflow" / "numba" / fingerprint)
