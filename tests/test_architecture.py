"""The package reads one way (issue 15, docs/architecture.md): no module imports a private name of another, no
object reads or writes another's private attributes, no importlib/inspect dispatch, and imports go down the layer
order and never up. And no module, benchmark or example sets a warning filter for the whole process.

The checks read the source of `ancf_fem/` and `forms/` with `ast`, so lazy imports inside functions count like
top-level ones; they import nothing of the package.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ancf_fem", "forms")

# The layer order, lowest first (docs/architecture.md, "Imports go one way"). A module may import from its own
# layer and from the layers before it. `forms/` (the pointwise physics) imports nothing of `ancf_fem`; the
# package facade `ancf_fem/__init__.py` sits on top and nothing inside imports it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("forms",),
    ("ancf_fem.errors", "ancf_fem.validate", "ancf_fem.version"),
    ("ancf_fem.fe",),
    ("ancf_fem.energy",),
    ("ancf_fem.model",),
    ("ancf_fem.post",),
    ("ancf_fem.io",),
    ("ancf_fem.solvers",),
    ("ancf_fem.app",),
    ("ancf_fem",),
)
# Names that look private but are another library's public API (the underscore only keeps them apart from field
# names): namedtuple's documented methods.
PUBLIC_UNDERSCORED = {"_asdict", "_fields", "_replace", "_make", "_field_defaults"}
# Modules whose only use is calling code by name or reading signatures; the two importlib submodules that read
# package data and metadata are not dispatch.
DISPATCH_MODULES = ("importlib", "inspect")
NOT_DISPATCH = ("importlib.metadata", "importlib.resources")


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _modules() -> dict[str, Path]:
    """Every module of the checked packages by its dotted name (a package by its own name)."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = _modules()
TREES = {name: ast.parse(path.read_text(), filename=str(path)) for name, path in MODULES.items()}


def _where(module: str, node: ast.AST) -> str:
    return f"{MODULES[module].relative_to(ROOT)}:{node.lineno}"


def _imports(module: str):
    """(node, target module, imported names) for every import statement of a module, at any depth."""
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(TREES[module]):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node, alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            names = tuple(alias.name for alias in node.names)
            # `from package import module` imports that module
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
            yield node, target, names
            for sub in subs:
                yield node, sub, ()


def _layer(module: str) -> int | None:
    """Index in LAYERS of a module of the checked packages (None for another library)."""
    if module.split(".")[0] not in PACKAGES:
        return None
    best, rank = -1, None
    for i, group in enumerate(LAYERS):
        for prefix in group:
            exact_only = prefix == "ancf_fem"
            if module == prefix or (not exact_only and module.startswith(prefix + ".")):
                if len(prefix) > best:
                    best, rank = len(prefix), i
    if rank is None:
        raise AssertionError(f"module {module} is in no layer: add it to LAYERS here and to docs/architecture.md")
    return rank


def test_every_module_has_a_layer():
    for module in MODULES:
        assert _layer(module) is not None


def test_no_module_imports_a_private_name():
    found = []
    for module in MODULES:
        for node, target, names in _imports(module):
            if any(_private(part) for part in target.split(".")):
                found.append(f"{_where(module, node)}: imports private module {target}")
            found += [f"{_where(module, node)}: imports {target}.{n}" for n in names if _private(n)]
    assert not found, "private names imported across modules:\n" + "\n".join(found)


def _owners(tree: ast.AST) -> set[int]:
    """ids of the expressions that stand for the object itself: `self`, `cls` and `super()`."""
    own = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id in ("self", "cls"):
            own.add(id(node))
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "super":
            own.add(id(node))
    return own


def test_no_object_reaches_into_another_objects_private_attributes():
    """`x._name` only on `self`, `cls` or `super()`: a module's private names and another object's private
    attributes are not read or written from outside (a private function of another module by `module._name`
    included)."""
    found = []
    for module, tree in TREES.items():
        own = _owners(tree)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and _private(node.attr) and node.attr not in PUBLIC_UNDERSCORED
                    and id(node.value) not in own):
                found.append(f"{_where(module, node)}: {ast.unparse(node)}")
            # the same by name: getattr(x, "_name"), hasattr, setattr, delattr
            elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in ("getattr", "hasattr", "setattr", "delattr") and len(node.args) >= 2
                    and isinstance(node.args[1], ast.Constant) and isinstance(node.args[1].value, str)
                    and _private(node.args[1].value) and id(node.args[0]) not in own):
                found.append(f"{_where(module, node)}: {ast.unparse(node)}")
    assert not found, "private attributes reached from outside their object:\n" + "\n".join(found)


def test_no_importlib_or_inspect_dispatch():
    """Code is called directly: no importlib, no inspect (signatures), no __import__, no globals() lookups."""
    found = []
    for module, tree in TREES.items():
        for node, target, names in _imports(module):
            for name in [f"{target}.{n}" for n in names] if names else [target]:
                if name.split(".")[0] in DISPATCH_MODULES and not any(
                        name == ok or name.startswith(ok + ".") for ok in NOT_DISPATCH):
                    found.append(f"{_where(module, node)}: imports {name}")
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in (
                    "__import__", "globals", "locals", "eval", "exec"):
                found.append(f"{_where(module, node)}: calls {node.func.id}()")
    assert not found, "dispatch by name:\n" + "\n".join(found)


def test_imports_go_down_the_layers():
    found = []
    for module in MODULES:
        mine = _layer(module)
        for node, target, _ in _imports(module):
            theirs = _layer(target)
            if theirs is None:
                continue
            if theirs > mine:
                found.append(f"{_where(module, node)}: {module} ({LAYERS[mine][0]}) imports {target} "
                             f"({LAYERS[theirs][0]}), a later layer")
            elif module.split(".")[0] == "forms" and target.split(".")[0] != "forms":
                found.append(f"{_where(module, node)}: forms imports {target}")
    assert not found, "imports against the layer order:\n" + "\n".join(found)


def test_the_layer_order_is_the_one_documented():
    """docs/architecture.md names the folders in the order of LAYERS."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    line = next((ln for ln in text.splitlines() if ln.startswith("Imports go one way")), None)
    assert line is not None, "docs/architecture.md has no line starting 'Imports go one way'"
    names = ["forms/", "errors.py", "fe/", "energy/", "model.py", "post/", "io/", "solvers/", "app/", "__init__.py"]
    positions = [line.find(f"`{n}`") for n in names]
    assert all(p >= 0 for p in positions), f"{[n for n, p in zip(names, positions) if p < 0]} missing in: {line}"
    assert positions == sorted(positions), f"order differs from LAYERS: {line}"


def test_every_module_is_on_the_architecture_page():
    """docs/architecture.md's table names every module of ancf_fem/ and forms/ (a newcomer finds each there)."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    table = text[text.index("| folder |"):text.index("Imports go one way")]
    missing = [str(path.relative_to(ROOT)) for path in MODULES.values()
               if path.name != "__init__.py" and f"`{path.name}`" not in table]
    assert not missing, f"modules missing in the table of docs/architecture.md: {missing}"


@pytest.mark.parametrize("bad, rule", [
    ("from ancf_fem.fe.joints import _GAUSS3\n", test_no_module_imports_a_private_name),
    ("def f(model):\n    return model._disc\n", test_no_object_reaches_into_another_objects_private_attributes),
    ("def f(p):\n    return getattr(p, '_indices')\n", test_no_object_reaches_into_another_objects_private_attributes),
    ("import importlib\n", test_no_importlib_or_inspect_dispatch),
    ("def f():\n    from inspect import signature\n", test_no_importlib_or_inspect_dispatch),
    ("def f():\n    from ancf_fem.post import kinematics\n", test_imports_go_down_the_layers),
    ("import ancf_fem\n", test_imports_go_down_the_layers),
])
def test_each_rule_catches_its_violation(bad, rule, monkeypatch):
    """The checks are not vacuous: a planted violation in a lower layer (fe/) fails each of them."""
    name = "ancf_fem.fe.planted"
    monkeypatch.setitem(MODULES, name, ROOT / "ancf_fem" / "fe" / "planted.py")
    monkeypatch.setitem(TREES, name, ast.parse(bad))
    with pytest.raises(AssertionError, match="planted.py"):
        rule()


# ---- no process-wide warning filter ----------------------------------------------------------------------------
FILTERS = ("simplefilter", "filterwarnings", "resetwarnings")


def _global_warning_filters(tree: ast.AST) -> list[int]:
    """Lines of warnings.simplefilter / filterwarnings / resetwarnings calls outside a ``with
    warnings.catch_warnings()`` block (which restores the filters on leaving it)."""
    found: list[int] = []

    def scoped(node: ast.With) -> bool:
        return any(isinstance(i.context_expr, ast.Call) and isinstance(i.context_expr.func, ast.Attribute) and
                   i.context_expr.func.attr == "catch_warnings" for i in node.items)

    def visit(node: ast.AST, inside: bool) -> None:
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in FILTERS \
                and isinstance(node.func.value, ast.Name) and node.func.value.id == "warnings" and not inside:
            found.append(node.lineno)
        inside = inside or (isinstance(node, (ast.With, ast.AsyncWith)) and scoped(node))
        for child in ast.iter_child_nodes(node):
            visit(child, inside)

    visit(tree, False)
    return found


def test_no_module_or_script_changes_the_warning_filters_for_the_whole_process():
    """A filter set at module level or in a function outside ``warnings.catch_warnings`` stays for everything run
    after it in the process (the test session, a caller of a benchmark's function): scope it or leave it out."""
    found = []
    for folder in PACKAGES + ("benchmarks", "examples"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            found += [f"{path.relative_to(ROOT)}:{line}" for line in _global_warning_filters(ast.parse(path.read_text()))]
    assert not found, f"process-wide warning filters: {found}"
    planted = "import warnings\ndef main():\n    warnings.simplefilter('ignore')\n" \
              "    with warnings.catch_warnings():\n        warnings.simplefilter('ignore')\n"
    assert _global_warning_filters(ast.parse(planted)) == [3]          # the check is not vacuous
