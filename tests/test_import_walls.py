"""The walls between the project's rooms, read from the code's own import statements (lazy ones
inside functions included; package `__init__.py` files, which only import their modules so that
they register, are left out of the room picture), and no import circle between its modules."""

import ast
from pathlib import Path

import pytest

from harness.plugins import MOVED_MODULES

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


def _module_imports(module: str, path: Path) -> set[str]:
    """The project modules `module` imports, each named once: `import a.b` counts a.b, `from a import
    b` counts a.b when that is a module, else a (a name defined in a's `__init__.py`); relative
    imports resolved. Lazy imports inside functions count, as do TYPE_CHECKING ones."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[: len(package) - node.level + 1] + ([node.module] if node.module else [])) if node.level else node.module
            submodules = {f"{base}.{alias.name}" for alias in node.names} & MODULES.keys()
            found |= submodules
            if len(submodules) < len(node.names):
                found.add(base)
    return {name for name in found if name in MODULES and name != module}


def _circle(arrows: dict[str, set[str]]) -> tuple[str, ...] | None:
    """One circle of the directed graph `arrows` (node -> the nodes it imports), or None."""
    done: set[str] = set()

    def walk(node: str, path: tuple[str, ...]) -> tuple[str, ...] | None:
        for nxt in sorted(arrows.get(node, ())):
            if nxt in path:
                return (*path[path.index(nxt) :], nxt)
            if nxt not in done:
                found = walk(nxt, (*path, nxt))
                if found:
                    return found
        done.add(node)
        return None

    for node in sorted(arrows):
        if node not in done and (found := walk(node, (node,))):
            return found
    return None


def test_the_projects_modules_form_no_import_circle():
    """No module of harness, methods, tasks or benchmarks imports itself round a circle, not even
    through a lazy import inside a function (python resolves such a circle only by import order)."""
    arrows = {m: _module_imports(m, p) for m, p in MODULES.items()}
    circle = _circle(arrows)
    assert circle is None, " -> ".join(circle)


def test_the_circle_finder_finds_a_circle():
    assert _circle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ("a", "b", "c", "a")
    assert _circle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def _harness_room(module: str) -> str:
    """A package under harness/ is one room; each module at harness/'s top is its own room."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 2 or (ROOT / "harness" / parts[-1]).is_dir() else module


def test_the_rooms_of_harness_form_no_circle():
    """harness/'s packages (protocol, records, logs, console, launch, sweep, report) and its top-level
    modules import each other one way only (harness/README.md, "Which way imports go")."""
    arrows: dict[str, set[str]] = {}
    for m, p in _files("harness"):
        for t in _module_imports(m, p):
            if _under(t, "harness") and _harness_room(m) != _harness_room(t):
                arrows.setdefault(_harness_room(m), set()).add(_harness_room(t))
    circle = _circle(arrows)
    assert circle is None, " -> ".join(circle)


TASK_FAMILIES = sorted(p.parent.name for p in (ROOT / "tasks").glob("*/__init__.py"))
SHARED_TASK_MODULES = sorted(m for m, p in MODULES.items() if p.parent == ROOT / "tasks" and p.name != "__init__.py")


def test_there_are_task_families_and_shared_task_modules():
    assert {"robosuite", "maniskill", "mycobot", "twin"} <= set(TASK_FAMILIES)
    assert "tasks.rgb_variant" in SHARED_TASK_MODULES


@pytest.mark.parametrize("family", TASK_FAMILIES)
def test_a_task_family_imports_no_other_family(family):
    """tasks/<family>/ may import harness, its own modules and the shared modules at the top of
    tasks/ (rgb_variant, ...); never another family (the real arm's code stays apart from the twins')."""
    others = [f"tasks.{f}" for f in TASK_FAMILIES if f != family]
    bad = [(m, t) for m, p in _files(f"tasks.{family}") for t in _module_imports(m, p) if any(_under(t, o) for o in others)]
    assert not bad


def test_the_shared_task_modules_import_no_family():
    """What every family shares imports none of them (else one family would reach another through
    it); a moved module's old path, a forwarding shim, imports only its new one."""
    bad = []
    for m in SHARED_TASK_MODULES:
        allowed = {MOVED_MODULES[m]} if m in MOVED_MODULES else set()
        bad += [(m, t) for t in _module_imports(m, MODULES[m]) if any(_under(t, f"tasks.{f}") for f in TASK_FAMILIES) and t not in allowed]
    assert not bad


def test_harness_reaches_methods_and_tasks_only_through_the_registry():
    """No harness module imports methods, tasks or benchmarks, and none but the registry (discovery)
    imports them by name at run time (`importlib.import_module("methods...")`)."""
    bad = []
    for m, p in _files("harness"):
        if m == "harness.registry":
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                name = getattr(node.func, "attr", getattr(node.func, "id", ""))
                if name in ("import_module", "__import__") and node.args[0].value.split(".")[0] in ("methods", "tasks", "benchmarks"):
                    bad.append((m, node.args[0].value))
    assert not bad
