"""Finding liblol.so: LOL_LIBRARY first, then next to the package, then the build tree; a clear
message listing what was tried when none works."""

import os
import pathlib
import shutil
import subprocess
import sys

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "lol"


def run_import(tmp_path, library):
    copy = tmp_path / "site" / "lol"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(copy.parent))
    env.pop("LOL_LIBRARY", None)
    if library is not None:
        env["LOL_LIBRARY"] = str(library)
    return subprocess.run([sys.executable, "-c", "import lol; print(lol.version())"], env=env,
                          capture_output=True, text=True, cwd=tmp_path)


def test_a_missing_library_says_what_was_tried(tmp_path):
    result = run_import(tmp_path, tmp_path / "nowhere" / "liblol.so")
    assert result.returncode != 0
    assert "could not find the shared library liblol.so" in result.stderr
    assert "LOL_LIBRARY" in result.stderr
    assert str(tmp_path / "nowhere" / "liblol.so") in result.stderr


def test_lol_library_points_at_the_library(tmp_path):
    import lol  # the library these tests already run against
    path = lol._lib._name
    result = run_import(tmp_path, path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == lol.version()


def test_next_to_the_package(tmp_path):
    import lol
    copy_dir = tmp_path / "site" / "lol"
    result = run_import(tmp_path, None)  # nothing found: the copy has no library beside it
    assert result.returncode != 0
    shutil.copy(lol._lib._name, copy_dir / "liblol.so")
    env = dict(os.environ, PYTHONPATH=str(copy_dir.parent))
    env.pop("LOL_LIBRARY", None)
    found = subprocess.run([sys.executable, "-c", "import lol; print(lol._lib._name)"], env=env,
                           capture_output=True, text=True, cwd=tmp_path)
    assert found.returncode == 0, found.stderr
    assert found.stdout.strip() == str(copy_dir / "liblol.so")
