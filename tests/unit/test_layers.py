"""flexbeam's imports run down its layers: no module imports a layer above its own.

The layers, bottom up (docs/development.md, Layout): errors, io, model, structure, aero, system (the set-up
and the numpy reference), engine (the one binding to the compiled engine), analysis,
timedomain, fmu, linear, then the executors campaign, sweep and cli.  Every ``import`` of every
module counts, deferred ones inside functions too.  The exceptions are the ones docs/development.md
names: the aircraft dataclasses hold their aerodynamic description (model/aircraft.py imports
aero/data.py, model/config.py the aerodynamics reader), the aircraft file's node places by
fraction or position and the root angle use the mesh's own node placement
(structure/geometry.py, deferred imports in model/config.py and model/root_angle.py), and the
executors may read the package's version and each other's pieces.
"""
from __future__ import annotations

import ast
from pathlib import Path

import flexbeam

PACKAGE = Path(flexbeam.__file__).resolve().parent
ORDER = ["errors", "io", "model", "structure", "aero", "system", "engine", "analysis", "timedomain", "fmu", "linear",
         "campaign", "sweep", "cli"]
EXECUTORS = {"campaign", "sweep", "cli"}
EXCEPTIONS = {("flexbeam.model.aircraft", "flexbeam.aero.data"), ("flexbeam.model.config", "flexbeam.aero.reader"),
              ("flexbeam.model.config", "flexbeam.structure.geometry"),
              ("flexbeam.model.root_angle", "flexbeam.structure.geometry")}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _imports(path: Path, module: str, package: str):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            yield target
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


def test_imports_run_downward():
    rank = {name: i for i, name in enumerate(ORDER)}
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        module = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
        mine = _layer(module)
        if mine is None or mine == "__main__":
            continue
        for target in _imports(path, module, package):
            theirs = _layer(target) if target.startswith("flexbeam.") else None
            if theirs is None or (module, target) in EXCEPTIONS:
                continue
            if mine in EXECUTORS and (theirs in EXECUTORS or target == "flexbeam"):
                continue
            if rank.get(theirs, -1) > rank[mine]:
                bad.append(f"{module} imports {target}")
    assert not bad, "imports up the layers: " + "; ".join(bad)


def test_every_layer_is_a_package():
    assert all((PACKAGE / name / "__init__.py").exists() for name in ORDER if name not in ("errors", "cli"))
