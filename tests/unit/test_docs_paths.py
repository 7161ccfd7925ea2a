"""The README and the documentation pages name files and Python objects of the repository: each
named path exists and each dotted flexbeam/cosim name resolves (a moved module, a renamed test
or a removed function shows here, not as a dead reference in the documentation)."""
from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "notebooks" / "README.md"]
PATH = re.compile(r"(?<![\w/.])((?:flexbeam|cosim|tests|fmu_src|examples|tools|benchmarks|notebooks|docs)/[^\s`'\"),;:]*)")
DOTTED = re.compile(r"`((?:flexbeam|cosim)(?:\.[A-Za-z_]\w*)+)")


def _code_spans(text: str) -> list[str]:
    """Inline code and fenced blocks: where the pages name files and objects."""
    return re.findall(r"```.*?```|`[^`\n]+`", text, flags=re.S)


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_named_paths_exist_and_names_resolve(page):
    spans = _code_spans(page.read_text())
    # a pattern (<name>, *, {a,b}) or a pair such as trim.c/.h names no single file
    paths = {m.rstrip(".") for s in spans for m in PATH.findall(s) if not any(c in m for c in "<*{[") and "/." not in m}
    missing = sorted(p for p in paths if not any((ROOT / (p + suffix)).exists() for suffix in ("", ".md", ".ipynb")))
    names = {m for s in spans for m in DOTTED.findall(s)}
    unresolved = sorted(n for n in names if not _resolves(n))
    assert not missing and not unresolved, f"missing paths {missing}; unresolved names {unresolved}"
