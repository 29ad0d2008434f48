"""docs/python.md runs: its ```python blocks, in order and in one namespace,
from a folder laid out as the repository (configs/ linked) with the shared records at
../shared/records, as the page says. A block that raises fails the test naming its line.

Run by ctest (python_docs) with PYTHONPATH=build/python, VIDA_EXE, VIDA_SOURCE_DIR and
VIDA_SHARED_DIR set; skipped without the shared records, a failure in CI (tests/shared_data.py)."""
import contextlib
import io
import os
import pathlib
import re

import shared_data

SRC = pathlib.Path(os.environ["VIDA_SOURCE_DIR"])
SHARED = pathlib.Path(shared_data.shared_dir(str(SRC)))


def blocks(text):
    """(line, code) of each ```python block."""
    return [(text[:m.start()].count("\n") + 2, m.group(1))
            for m in re.finditer(r"^```python\n(.*?)^```", text, re.S | re.M)]


def test_every_python_block_runs(tmp_path):
    shared_data.pytest_require(str(SHARED / "records" / "index.json"),
                               "docs/python.md runs on the shared records")
    found = blocks((SRC / "docs" / "python.md").read_text())
    assert len(found) >= 6, "docs/python.md lost its walk-through"
    repo = tmp_path / "repo"
    repo.mkdir()
    (repo / "configs").symlink_to(SRC / "configs")
    (tmp_path / "shared").symlink_to(SHARED)
    old = os.getcwd()
    os.chdir(repo)
    try:
        namespace = {"__name__": "__docs__"}
        for line, code in found:
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                try:
                    exec(compile(code, f"docs/python.md:{line}", "exec"), namespace)
                except Exception as e:
                    raise AssertionError(f"docs/python.md:{line}: the block raised {e!r}") from e
            assert out.getvalue().strip(), f"docs/python.md:{line}: the block printed nothing"
    finally:
        os.chdir(old)
    # The walk-through made its databases where it said.
    assert (repo / "demo.db").exists()
    magnitude = namespace["meta"].set_index("record")["magnitude"]
    assert magnitude["Rinaldi228.AT2"] == 6.69 and magnitude["RSN884_LANDERS_PSA000.AT2"] == 7.28
