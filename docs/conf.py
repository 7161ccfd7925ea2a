"""Sphinx configuration of flexbeam's documentation site.

Built by ``.ci/run`` (its third command) with warnings as errors::

    python -m sphinx -W --keep-going -b html docs out/site

Sphinx rather than MkDocs because the API reference comes from the numpydoc docstrings that
tests/test_docstrings.py enforces (autodoc + numpydoc), the pages stay Markdown (myst-parser,
through myst-nb) and the notebooks are rendered from their stored outputs by myst-nb without a
kernel or a pandoc binary.  Nothing is executed: the build takes seconds.
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))          # cosim and flexbeam from this checkout

import flexbeam  # noqa: E402

project = "flexbeam"
author = "the flexbeam developers"
copyright = "the flexbeam developers, MIT licence"
version = release = flexbeam.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
# the figure generators, their data and the scripts are not pages
exclude_patterns = ["_build", "_generated", "scripts", "notebooks/README.md", "figures/*.json", "**/.ipynb_checkpoints"]

# Notebooks: their stored outputs, never executed (the test suite executes them)
nb_execution_mode = "off"
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# API reference: the docstrings as written (numpydoc), members listed by the pages
autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the numpydoc Parameters sections state types and units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "furo"
html_title = f"flexbeam {release}"
html_static_path: list[str] = []

# docstrings write |lambda| and |beta| for magnitudes: literal text, not substitutions
rst_prolog = """
.. |lambda| replace:: \\|lambda\\|
.. |beta| replace:: \\|beta\\|
"""


def _command_help(main, argv: list[str]) -> str:
    """What ``main(argv)`` prints for ``--help`` (argparse exits after printing)."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        try:
            main(argv)
        except SystemExit:
            pass
    return buf.getvalue().rstrip()


def _write_command_help(app) -> None:
    """docs/_generated/commands.md: every command's ``--help`` from the installed parsers, so the
    Commands page cannot drift from the command line (generated at each build, not committed)."""
    import os
    import re

    from cosim.__main__ import main as cosim_main
    from flexbeam.cli import main as flexbeam_main

    os.environ["COLUMNS"] = "100"          # argparse's wrapping width, the same on every machine
    top = _command_help(flexbeam_main, ["--help"])
    # the sub-commands: listed as {a,b,...} or, under a COMMAND metavar, one per indented line
    braces = re.search(r"\{([a-z_,-]+)\}", top)
    positional = top.split("positional arguments:", 1)[1].split("\n\n", 1)[0]
    commands = braces.group(1).split(",") if braces else re.findall(r"^ {4}([a-z][a-z_-]*)\s", positional, flags=re.M)
    if not commands:
        raise RuntimeError(f"no sub-command found in `flexbeam --help`:\n{top}")
    parts = ["## flexbeam", "", "```text", top, "```", ""]
    for cmd in commands:
        argv = [cmd, "build"] if cmd == "fmu" else [cmd]
        parts += [f"## flexbeam {' '.join(argv)}", "", "```text", _command_help(flexbeam_main, argv + ["--help"]),
                  "```", ""]
    parts += ["## cosim run", "", "```text", _command_help(cosim_main, ["run", "--help"]), "```", ""]
    out = Path(app.srcdir) / "_generated" / "commands.md"
    out.parent.mkdir(exist_ok=True)
    text = "\n".join(parts)
    if not out.exists() or out.read_text() != text:   # unchanged: no rebuild of the page
        out.write_text(text)


def setup(app):
    app.connect("builder-inited", _write_command_help)
