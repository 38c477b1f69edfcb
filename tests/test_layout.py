"""The package reads as one corridor of stages (docs/layout.md): a stage
imports only earlier stages plus the shared basics (errors, frame,
tolerances, geometry); nothing in the library imports the test tooling; no
module imports another module's private (``_``) names."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "o3dbody"

#: Corridor position of each module (its longest matching prefix); a module
#: may import modules at its own position or earlier.
RANK = {
    "o3dbody.errors": 0, "o3dbody.frame": 0, "o3dbody.tolerances": 0,
    "o3dbody.geometry": 1,
    "o3dbody.io.read": 2,
    "o3dbody.intake": 3,
    "o3dbody.landmarks": 4,
    "o3dbody.skeleton": 5,
    "o3dbody.wireframe": 6,
    "o3dbody.sweep": 7,
    "o3dbody.result": 8,
    "o3dbody.io": 9,              # the bundle and schema: what a run writes
    "o3dbody.measure": 9,         # measurements: geometry on the stages' points; its CSV writer
    "o3dbody.pipeline": 10,
    "o3dbody.viz": 11,
    "o3dbody.cli": 12, "o3dbody.__main__": 12, "o3dbody": 12,
    "o3dbody.testing": 13,
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _rank(module: str) -> int:
    best = max((k for k in RANK if module == k or module.startswith(k + ".")), key=len)
    return RANK[best]


def _imports(path: Path):
    """(imported module, names, line) of every import in a file (relative
    imports resolved; function-level imports included)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, [], node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            yield mod, [a.name for a in node.names], node.lineno


def _sources(*dirs):
    for d in dirs:
        yield from sorted((ROOT / d).rglob("*.py"))


LIBRARY = list(_sources("o3dbody"))


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: _module_name(p))
def test_stage_imports_only_earlier_stages(path):
    me = _module_name(path)
    mine = _rank(me)
    for mod, names, line in _imports(path):
        targets = [mod] if not mod.startswith("o3dbody") else [mod] + [
            f"{mod}.{n}" for n in names if (PKG / Path(*mod.split(".")[1:]) / f"{n}.py").is_file()
            or (PKG / Path(*mod.split(".")[1:]) / n).is_dir()]
        for t in targets:
            if t.split(".")[0] == "tools":
                pytest.fail(f"{me}:{line} imports the repository tooling {t}")
            if not t.startswith("o3dbody"):
                continue
            assert not (t.startswith("o3dbody.testing") and not me.startswith("o3dbody.testing")), \
                f"{me}:{line} imports the test tooling {t}"
            assert _rank(t) <= mine, f"{me}:{line} (stage {mine}) imports the later {t} ({_rank(t)})"


@pytest.mark.parametrize("path", LIBRARY + list(_sources("tests", "tools", "benchmarks")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_names_cross_modules(path):
    me = _module_name(path)
    tree = ast.parse(path.read_text())
    aliases = set()
    for mod, names, line in _imports(path):
        bad = [n for n in names if n.startswith("_") and not n.startswith("__")]
        assert not bad or mod == me, f"{me}:{line} imports private {bad} from {mod}"
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            aliases |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            aliases |= {a.asname or a.name for a in node.names}
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in aliases and node.attr.startswith("_")
                and not node.attr.startswith("__")):
            pytest.fail(f"{me}:{node.lineno} uses private {node.value.id}.{node.attr}")


def test_tooling_is_not_in_the_wheel():
    import tomllib

    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert cfg["tool"]["setuptools"]["packages"]["find"]["include"] == ["o3dbody*"]
    assert not (PKG / "makehuman.py").exists()


def test_every_data_file_the_package_reads_is_in_the_wheel():
    """A data file left out of ``package-data`` is missing from a wheel
    install (``pip install .``), where ``import o3dbody`` then fails:
    o3dbody/measure/definitions.json was, until it was listed."""
    import tomllib

    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    declared = {(pkg, name) for pkg, names in cfg["tool"]["setuptools"]["package-data"].items()
                for name in names}
    found = {(".".join(p.parent.relative_to(ROOT).parts), p.name) for p in PKG.rglob("*")
             if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts}
    assert found, "no data files found: the test looks in the wrong place"
    assert found <= declared, f"not in pyproject.toml's package-data: {sorted(found - declared)}"
