"""The Python examples of the README and the documentation site run as written: every ```python
block of the pages below, in order, in a fresh namespace per page, from a directory that has the repository's
examples/ and an empty out/ (what the pages tell a user to run from the repository's top).  A page
whose example no longer matches the API fails here, not in a user's hands."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["README.md", "docs/python_api.md", "docs/linear_models.md"]


def _blocks(page: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", (ROOT / page).read_text(), flags=re.S | re.M)


@pytest.mark.parametrize("page", PAGES)
def test_the_pages_python_examples_run(page, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    if page.endswith("linear_models.md"):
        pytest.importorskip("control")
    blocks = _blocks(page)
    assert blocks, f"{page} has no python example"
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    (tmp_path / "out").mkdir()
    monkeypatch.chdir(tmp_path)
    import matplotlib

    matplotlib.use("Agg")
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, page, "exec"), namespace)
    if any("out/" in block for block in blocks):   # what it says it writes, it writes there
        assert any((tmp_path / "out").iterdir()), f"{page}'s example writes nothing to out/"
