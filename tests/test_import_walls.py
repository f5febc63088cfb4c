"""The walls between the project's rooms, read from the code's own import statements (lazy ones
inside functions included; package `__init__.py` files, which only import their modules so that
they register, are left out of the room picture)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module(p): p for top in ("harness", "methods", "tasks", "benchmarks") for p in (ROOT / top).rglob("*.py")}


def _imports(path: Path) -> set[str]:
    """The project modules `path` imports (`from a.b import c` counts a.b.c when that is a module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            found.add(node.module)
            found |= {f"{node.module}.{alias.name}" for alias in node.names}
    return {name for name in found if name in MODULES}


def _room(module: str) -> str:
    return module.rsplit(".", 1)[0]


def _files(top: str) -> list[tuple[str, Path]]:
    return [(m, p) for m, p in sorted(MODULES.items()) if m == top or m.startswith(top + ".")]


def _under(module: str, top: str) -> bool:
    return module == top or module.startswith(top + ".")


def test_the_selection_maths_imports_nothing_of_methods_outside_it():
    bad = [(m, t) for m, p in _files("methods.selection") for t in _imports(p) if _under(t, "methods") and not _under(t, "methods.selection")]
    assert not bad


@pytest.mark.parametrize("top", ["methods", "tasks"])
def test_no_method_or_task_module_imports_the_runner_or_the_benchmarks(top):
    bad = [(m, t) for m, p in _files(top) for t in _imports(p) if t == "harness.runner" or _under(t, "benchmarks")]
    assert not bad


def test_methods_and_tasks_never_import_each_other_and_harness_imports_neither():
    bad = [(m, t) for m, p in _files("methods") for t in _imports(p) if _under(t, "tasks")]
    bad += [(m, t) for m, p in _files("tasks") for t in _imports(p) if _under(t, "methods")]
    bad += [(m, t) for m, p in _files("harness") for t in _imports(p) if _under(t, "methods") or _under(t, "tasks") or _under(t, "benchmarks")]
    assert not bad


def test_the_rooms_of_methods_form_no_circle():
    arrows: dict[str, set[str]] = {}
    for m, p in _files("methods"):
        if p.name == "__init__.py":
            continue
        for t in _imports(p):
            if _under(t, "methods") and MODULES[t].name != "__init__.py" and _room(m) != _room(t):
                arrows.setdefault(_room(m), set()).add(_room(t))

    def circle_from(room: str, path: tuple[str, ...]) -> tuple[str, ...] | None:
        for nxt in sorted(arrows.get(room, ())):
            if nxt in path:
                return (*path[path.index(nxt) :], nxt)
            found = circle_from(nxt, (*path, nxt))
            if found:
                return found
        return None

    circles = [c for room in sorted(arrows) if (c := circle_from(room, (room,)))]
    assert not circles, " -> ".join(circles[0])
    assert "methods.dt.sampling" not in arrows.get("methods.dt", set())  # the learner's loop takes its sampler from the table


SYNTHER_MATHS = ("edm", "denoiser", "normalizer", "diffusion", "fidelity")


@pytest.mark.parametrize("name", SYNTHER_MATHS)
def test_synthers_maths_imports_no_learner(name):
    path = ROOT / "methods" / "synther" / f"{name}.py"
    third_party = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            third_party |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            third_party.add(node.module.split(".")[0])
    assert "stable_baselines3" not in third_party
    assert all(t in {f"methods.synther.{m}" for m in SYNTHER_MATHS} for t in _imports(path) if _under(t, "methods")), _imports(path)
