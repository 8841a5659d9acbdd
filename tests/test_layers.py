"""The layers import downwards only, with no import hidden inside a function to dodge a cycle.

Every module of the four code folders is parsed (not imported) and each of its
imports of this package, at any depth, is resolved to a module and placed in a
layer: a module may import its own layer and the layers below it, never one
above, nor a sibling of its level (the two backends, for instance, are peers).
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = ("models", "sim", "analysis", "videos")  # compliant_grasp.<folder> (pyproject's package-dir)

# top to bottom; names on one level are independent peers
LAYERS = (
    ("compliant_grasp.analysis.cli", "compliant_grasp.entry"),
    ("compliant_grasp.analysis.jobs",),
    ("compliant_grasp.videos",),
    ("compliant_grasp.analysis.report",),
    ("compliant_grasp.analysis.studies",),
    ("compliant_grasp.analysis.evaluation", "compliant_grasp.analysis.runs"),
    ("compliant_grasp.analysis.store",),
    ("compliant_grasp.sim", "compliant_grasp.analysis.solver"),
    ("compliant_grasp.models",),
)
LONGEST_MODULE = 420  # lines


# The top-level package, compliant_grasp itself (its version and the Python entry points), is a folder of the
# analysis tree (pyproject's package-dir); its modules sit in the top layer beside the command line.
API_DIR = ROOT / "analysis" / "api"
API = "compliant_grasp"


def module_name(path: Path) -> str:
    if path.is_relative_to(API_DIR):
        rel, base = path.relative_to(API_DIR).with_suffix(""), [API]
    else:
        rel, base = path.relative_to(ROOT).with_suffix(""), ["compliant_grasp"]
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([*base, *parts])


def sources() -> list[Path]:
    return sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))


def imports(path: Path) -> list[tuple[str, int, bool]]:
    """(imported module, line, inside a function) for every import of compliant_grasp in the file."""
    tree = ast.parse(path.read_text())
    package = module_name(path) if path.name == "__init__.py" else module_name(path).rsplit(".", 1)[0]
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            local = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                found.extend((a.name, child.lineno, in_function) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module
                names = [f"{target}.{a.name}" for a in child.names]
                found.extend((n, child.lineno, in_function) for n in names)
            visit(child, local)

    visit(tree, False)
    return [(m, line, fn) for m, line, fn in found if m.startswith("compliant_grasp")]


def layer_of(module: str) -> tuple[int, str] | None:
    if module == API:  # the package's __init__: the entry points' layer
        return 0, "compliant_grasp.entry"
    best = None
    for level, names in enumerate(LAYERS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and (best is None or len(name) > len(best[1])):
                best = (level, name)
    return best


def violations(path: Path) -> list[str]:
    here = layer_of(module_name(path))
    assert here is not None, f"{path} is in no layer"
    out = []
    for target, line, in_function in imports(path):
        there = layer_of(target)
        if there is None:
            continue
        where = f"{path.relative_to(ROOT)}:{line} imports {target}"
        if there[0] < here[0]:
            out.append(f"{where}: upwards ({there[1]} is above {here[1]})")
        elif there[0] == here[0] and there[1] != here[1]:
            out.append(f"{where}: a peer of the same level ({there[1]} beside {here[1]})")
        if in_function:
            out.append(f"{where}: inside a function")
    return out


CONTAINER = "compliant_grasp.analysis"  # the folder of the analysis layers: it imports none of them


def layered() -> list[Path]:
    return [p for p in sources() if module_name(p) != CONTAINER]


def test_every_module_is_in_a_layer_and_the_container_imports_nothing():
    assert all(layer_of(module_name(p)) is not None for p in layered())
    assert imports(ROOT / "analysis" / "__init__.py") == []


def test_layers_import_downwards_only():
    found = [v for p in layered() for v in violations(p)]
    assert not found, "\n".join(found)


def test_the_checker_catches_an_upward_a_peer_and_a_hidden_import(tmp_path, monkeypatch):
    """The check itself fails on each kind of violating import (a copy of sim/api.py with three added)."""
    fake = ROOT / "sim" / "_layer_probe.py"
    text = ("from compliant_grasp.analysis.store import ResultStore\n"
            "from compliant_grasp.analysis.solver import run_trial\n"
            "def f():\n    from compliant_grasp.models import Scenario\n")
    try:
        fake.write_text(text)
        found = violations(fake)
    finally:
        fake.unlink()
    assert any("upwards" in v for v in found)
    assert any("peer" in v for v in found)
    assert any("inside a function" in v for v in found)


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_modules_stay_small(path):
    rel = str(path.relative_to(ROOT))
    assert len(path.read_text().splitlines()) <= LONGEST_MODULE, rel


KERNEL = ROOT / "analysis" / "solver" / "kernel"
LONGEST_KERNEL_FUNCTION = 80  # lines
MOST_KERNEL_PARAMETERS = 12


def kernel_functions():
    for path in sorted(KERNEL.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef):
                yield path.name, node


def test_kernel_functions_are_short_and_take_few_parameters():
    found = list(kernel_functions())
    assert len(found) > 30
    long = [(f, n.name, n.end_lineno - n.lineno + 1) for f, n in found
            if n.end_lineno - n.lineno + 1 > LONGEST_KERNEL_FUNCTION]
    many = [(f, n.name, len(n.args.args)) for f, n in found if len(n.args.args) > MOST_KERNEL_PARAMETERS]
    assert not long and not many, (long, many)


def test_every_package_folder_is_installed():
    """pyproject's package list names every folder with an __init__.py, so a wheel holds the whole tree."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {module_name(p) for p in sources() if p.name == "__init__.py"}
    assert found == listed, (found - listed, listed - found)
