"""docs/aircraft_file.md is the aircraft file's reference: every key the strict reader accepts
(flexbeam.model.config, flexbeam.aero.reader) is named on it, and the values a key may take are
the reader's."""
from __future__ import annotations

import re
from pathlib import Path

from flexbeam.aero import reader
from flexbeam.model import config

PAGE = (Path(__file__).resolve().parents[2] / "docs" / "aircraft_file.md").read_text()


def _named(key: str) -> bool:
    return re.search(rf"(^|[\s`\[(,]){re.escape(key)}([\s`=\]),.:]|$)", PAGE, flags=re.M) is not None


def test_every_key_the_reader_accepts_is_on_the_page():
    tables = {name: getattr(mod, name) for mod in (config, reader) for name in dir(mod)
              if name.startswith("_") and name.endswith("_KEYS") and isinstance(getattr(mod, name), tuple)}
    assert len(tables) > 15, sorted(tables)   # the readers' key tables were found
    missing = sorted({f"{key} ({name})" for name, keys in tables.items() for key in keys if not _named(key)})
    assert not missing, f"keys accepted by the aircraft file reader but not in docs/aircraft_file.md: {missing}"


def test_the_choices_on_the_page_are_the_readers():
    for value in (*reader.STALL_MODELS, *reader.GUST_MODELS, "clamped", "free"):
        assert f'"{value}"' in PAGE, value
