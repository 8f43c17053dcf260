"""The floor plan, held by walking the imports (ast): layers, circles, private names, sizes, extras, the README map."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "cranelib"

# Layers, lowest first: a module may import its own layer and those below it. kl and nn stand side by side
# (neither knows the crane nor the other); fe (the girder in OpenSees) stands beside them, knowing physics and
# inputs only; figures stands alone.
LAYERS = [
    {"_common"},
    {"physics"},
    {"inputs"},
    {"kl", "nn", "fe"},
    {"surrogate"},
    {"paper"},
    {"studies"},
    {"book"},
    {"__main__", "__init__"},
]
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}
#: extra rules beyond the ranks: (importer, imported) pairs that are refused even though the rank allows them
FORBIDDEN = {("kl", "nn"), ("nn", "kl"), ("kl", "physics"), ("nn", "physics"), ("kl", "inputs"), ("nn", "inputs"),
             ("fe", "kl"), ("fe", "nn"), ("kl", "fe"), ("nn", "fe")}
HEAVY_THIRD_PARTY = {"torch", "sklearn", "chaospy", "SALib", "openturns", "dask", "distributed", "zarr",
                     "matplotlib", "sympy", "tqdm", "yaml", "IPython", "myst_nb", "threadpoolctl", "scipy", "numba",
                     "numcodecs", "pandas", "papermill", "nbformat", "openseespy"}


def _modules():
    for path in sorted(PKG.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        yield ".".join(parts), is_pkg, path


def _imports(name, is_pkg, path):
    """Every import of a cranelib module in ``path``: (target dotted name, imported names, node, top-level?)."""
    tree = ast.parse(path.read_text())
    top = {id(n) for n in tree.body}
    pkg = name if is_pkg else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod == "cranelib" or mod.startswith("cranelib."):
                for a in node.names:
                    sub = f"{mod}.{a.name}"
                    is_mod = (ROOT / (sub.replace(".", "/") + ".py")).is_file() or (ROOT / sub.replace(".", "/")).is_dir()
                    yield (sub if is_mod else mod), (None if is_mod else a.name), node, id(node) in top
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("cranelib"):
                    yield a.name, None, node, id(node) in top


def _area(dotted):
    """The folder (concept) a module belongs to: the first component below cranelib."""
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _area_of_file(name):
    parts = name.split(".")
    if len(parts) == 1:
        return "__init__"
    return parts[1]


MODULES = list(_modules())
EDGES = [(name, tgt, attr, node, top) for name, is_pkg, path in MODULES for tgt, attr, node, top in _imports(name, is_pkg, path)]


def test_every_module_is_in_a_layer():
    unknown = sorted({_area_of_file(n) for n, _, _ in MODULES} - set(RANK) - {"figures"})
    assert not unknown, f"cranelib folders in no layer of this test: {unknown} (add them to LAYERS)"


def test_layers_point_one_way():
    bad = []
    for name, tgt, attr, node, _ in EDGES:
        src, dst = _area_of_file(name), _area(tgt)
        if src == dst or dst == "__init__" and attr == "__version__":
            continue
        if src == "figures" or dst == "figures" and src not in ("book", "__init__", "__main__"):
            bad.append(f"{name} imports {tgt} (figures import nothing of cranelib; only the book uses them)")
        elif (src, dst) in FORBIDDEN:
            bad.append(f"{name} imports {tgt} ({dst} is not {src}'s to know)")
        elif RANK.get(dst, 99) > RANK.get(src, -1):
            bad.append(f"{name} (layer {src}) imports {tgt} (layer {dst}, above it)")
    assert not bad, "imports against the layers:\n" + "\n".join(bad)


def _cycles(graph: dict, follow=lambda n, m: True) -> list:
    """The import circles of ``graph`` (``{module: imported modules}``), following an edge n -> m where ``follow``."""
    seen, stack, cycles = set(), [], []

    def visit(n):
        if n in stack:
            cycles.append(stack[stack.index(n):] + [n])
            return
        if n in seen:
            return
        seen.add(n)
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if follow(n, m):
                visit(m)
        stack.pop()

    for n in sorted(graph):
        visit(n)
    return cycles


def test_no_import_circles():
    graph = {}
    for name, tgt, _, _, _ in EDGES:
        if tgt != name:
            graph.setdefault(name, set()).add(tgt)
    known = {n for n, _, _ in MODULES}
    # a package's __init__ importing its own submodules is not a circle of modules
    cycles = _cycles(graph, lambda n, m: m in known and not (n.startswith(m + ".") and m != n))
    assert not cycles, "import circles: " + "; ".join(" -> ".join(c) for c in cycles[:5])


def test_no_private_name_crosses_a_folder():
    bad = []
    for name, tgt, attr, _, _ in EDGES:
        if _area_of_file(name) == _area(tgt):
            continue
        private_mod = any(p.startswith("_") and p not in ("_common", "__init__", "__main__")
                          for p in tgt.split(".")[1:])
        if private_mod or (attr and attr.startswith("_") and attr != "__version__"):
            bad.append(f"{name} imports {tgt}{'.' + attr if attr else ''}")
    assert not bad, "private names imported across a folder:\n" + "\n".join(bad)


#: folders whose import pulls a heavy third-party library (torch, dask, zarr, matplotlib, sympy, numba): the only
#: cranelib imports that may wait inside a function, so that e.g. the simulate command starts without torch and
#: ``import cranelib`` without numba (the jitted kernels, imported when a simulation first runs)
DEFERRABLE = ("cranelib.surrogate", "cranelib.nn", "cranelib.studies.sweep", "cranelib.studies.reproduce",
              "cranelib.figures", "cranelib.paper.derivation", "cranelib.physics.newmark", "cranelib.physics.lanes")


def test_intra_package_imports_are_at_the_top():
    lazy = [f"{name}:{node.lineno} imports {tgt}" for name, tgt, _, node, top in EDGES
            if not top and not tgt.startswith(DEFERRABLE) and _area_of_file(name) not in ("__init__",)
            and not (name == "cranelib.__main__" and tgt.startswith("cranelib.studies"))]  # a command's study
    assert not lazy, "cranelib imports inside functions (lazy imports are for heavy third-party libraries):\n" + \
        "\n".join(lazy)


def test_no_module_over_550_lines():
    long = [f"{p.relative_to(ROOT)} ({n} lines)" for _, _, p in MODULES if (n := len(p.read_text().splitlines())) > 550]
    assert not long, f"modules over 550 lines: {long}"


def _is_jitted(fn):
    return any("njit" in ast.unparse(d) or "jit" == ast.unparse(d).split("(")[0].split(".")[-1] for d in fn.decorator_list)


def test_no_function_with_more_than_12_parameters_outside_jitted_kernels():
    bad = []
    for name, _, path in MODULES:
        for fn in ast.walk(ast.parse(path.read_text())):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _is_jitted(fn):
                a = fn.args
                n = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) - (1 if a.args and a.args[0].arg in ("self", "cls") else 0)
                if n > 12:
                    bad.append(f"{name}.{fn.name} ({n} parameters, line {fn.lineno})")
    assert not bad, "functions with more than 12 parameters:\n" + "\n".join(bad)


def test_readme_map_has_one_line_per_folder():
    text = (ROOT / "README.md").read_text()
    rows = re.findall(r"^\| `(cranelib/[^`]*)` \|", text, flags=re.M)
    folders = sorted("cranelib/" if d == PKG else f"{d.relative_to(ROOT).as_posix()}/"
                     for d in [PKG, *PKG.rglob("*")] if d.is_dir() and (d / "__init__.py").is_file())
    assert len(rows) == len(set(rows)), f"README map rows repeated: {rows}"
    assert sorted(rows) == folders, (f"README's map is out of date: folders without a row "
                                     f"{sorted(set(folders) - set(rows))}, rows without a folder {sorted(set(rows) - set(folders))}")


# ----------------------------------------------------------------------------------------------- the builder
BUILDER = ROOT / "book" / "builder"


def _builder_imports():
    """``{builder module: set of builder modules it imports}`` and ``{builder module: cranelib modules it imports}``
    (the builder package ``book/builder/``, imported as ``builder``)."""
    mine, lib = {}, {}
    for path in sorted(BUILDER.glob("*.py")):
        name = "builder" if path.stem == "__init__" else f"builder.{path.stem}"
        mine[name], lib[name] = set(), set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                mod = node.module or ""
                if node.level:
                    mod = "builder" + (f".{mod}" if mod else "")
                targets = [mod] if mod != "builder" else [f"builder.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            for t in targets:
                if t == "builder" or t.startswith("builder."):
                    mine[name].add(t)
                elif t == "cranelib" or t.startswith("cranelib."):
                    lib[name].add(t)
    return mine, lib


def test_the_library_never_imports_the_builder():
    bad = [f"{name} imports {tgt}" for name, tgt, _, _, _ in EDGES if tgt.split(".")[0] in ("builder", "book")]
    for _, _, path in MODULES:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else \
                    [a.name for a in node.names] if isinstance(node, ast.Import) else []
                bad += [f"{path.relative_to(ROOT)}:{node.lineno} imports {n}" for n in names
                        if n.split(".")[0] in ("builder", "book")]
    assert not bad, "the library imports the builder (book/builder/ sits above it):\n" + "\n".join(bad)


def test_the_builder_imports_the_library_without_circles_and_no_private_names():
    mine, lib = _builder_imports()
    assert set(mine) >= {"builder", "builder.stages", "builder.cache", "builder.schedule"}, sorted(mine)
    cycles = _cycles(mine)
    assert not cycles, "import circles in the builder: " + "; ".join(" -> ".join(c) for c in cycles[:5])
    private = [f"{n} imports {t}" for n, ts in lib.items() for t in ts
               if any(p.startswith("_") and p not in ("_common",) for p in t.split(".")[1:])]
    assert not private, private
    assert any(lib.values()), "the builder imports nothing of the library"  # it does: the test reads its imports


def test_no_builder_module_over_550_lines():
    long = [f"{p.relative_to(ROOT)} ({n} lines)" for p in sorted(BUILDER.glob("*.py"))
            if (n := len(p.read_text().splitlines())) > 550]
    assert not long, f"builder modules over 550 lines: {long}"


def _notebook_imports() -> set[str]:
    """The cranelib modules the notebooks of book/ import (``from cranelib import book`` names the package)."""
    import nbformat

    out = set()
    for path in sorted((ROOT / "book").glob("*.ipynb")):
        for cell in nbformat.read(path, as_version=4).cells:
            if cell.cell_type != "code":
                continue
            for node in ast.walk(ast.parse(cell.source)):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cranelib"):
                    out |= {f"{node.module}.{a.name}" for a in node.names} | {node.module}
                elif isinstance(node, ast.Import):
                    out |= {a.name for a in node.names if a.name.startswith("cranelib")}
    return out


def test_cranelib_book_holds_only_what_the_chapters_import():
    """Every module of cranelib/book is reached from the notebooks' imports (directly, through the package's face
    or a chapter module): what only the builder uses lives in book/builder/."""
    known = {n for n, _, _ in MODULES}
    graph = {}
    for name, tgt, _, _, _ in EDGES:
        graph.setdefault(name, set()).add(tgt)
    todo = [m for m in _notebook_imports() if m in known]
    reached = set()
    while todo:
        m = todo.pop()
        if m in reached:
            continue
        reached.add(m)
        todo += [t for t in graph.get(m, ()) if t in known]
        if "." in m:  # a module's package is imported with it
            todo.append(m.rpartition(".")[0])
    book = sorted(n for n in known if n == "cranelib.book" or n.startswith("cranelib.book."))
    unreached = [n for n in book if n not in reached]
    assert not unreached, f"cranelib/book modules no chapter imports (move them to book/builder/): {unreached}"


def test_the_chapters_face_exports_its_own_names_only():
    """``from cranelib import book as bu``: the face re-exports nothing of cranelib.studies or cranelib.paper (the
    chapters import those from their own modules), and every name it exports is its own package's."""
    import cranelib.book as face

    imported = [(tgt, attr) for name, tgt, attr, _, _ in EDGES if name == "cranelib.book"]
    foreign = [f"{tgt}{'.' + attr if attr else ''}" for tgt, attr in imported if not tgt.startswith("cranelib.book")]
    assert not foreign, f"cranelib/book/__init__.py re-exports {foreign}"
    for n in face.__all__:
        mod = getattr(getattr(face, n), "__module__", None) or "cranelib.book"
        assert mod.startswith("cranelib.book"), f"bu.{n} comes from {mod}"


# ----------------------------------------------------------------------------------------------- extras
_BLOCKER = textwrap.dedent("""
    import importlib.abc, sys
    BLOCKED = set(sys.argv[1].split(","))
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)")
    sys.meta_path.insert(0, Block())
    sys.argv = sys.argv[1:]
""")
NOT_CORE = sorted(HEAVY_THIRD_PARTY - {"scipy", "numba"})


def _run_without(blocked, code):
    script = _BLOCKER + textwrap.dedent(code)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-c", script, ",".join(blocked)], capture_output=True, text=True,
                          timeout=300, env=env, cwd=ROOT)


@pytest.mark.slow
def test_core_runs_with_numpy_scipy_numba_only():
    r = _run_without(NOT_CORE, """
        import numpy as np
        import cranelib as cl
        X = cl.sample_inputs(4, seed=1)
        R = cl.simulate_batch(X)
        kl = cl.KLExpansion.fit(R.displacement, R.t)
        assert np.isfinite(kl.eigenvalues).all()
        print("core ok", R.displacement.shape)
    """)
    assert r.returncode == 0 and "core ok" in r.stdout, r.stderr[-2000:]


@pytest.mark.parametrize("module, extra", [("cranelib.surrogate", "surrogates"), ("cranelib.nn", "surrogates"),
                                           ("cranelib.studies.sweep", "sweep"), ("cranelib.figures.paper", "figures")])
def test_a_missing_extra_is_a_one_line_error_naming_it(module, extra):
    r = _run_without(NOT_CORE, f"""
        import importlib
        try:
            importlib.import_module({module!r})
        except ImportError as e:
            print(type(e).__name__ + ": " + str(e))
        else:
            print("imported")
    """)
    out = r.stdout.strip()
    kind = "ImportError: " if module.startswith("cranelib.figures") else "MissingExtraError: "  # figures stand alone
    assert r.returncode == 0 and out.startswith(kind), (out, r.stderr[-1500:])
    assert f"cranelib[{extra}]" in out and "\n" not in out, out


# ----------------------------------------------------------------------------------------------- tests
#: the cross-cutting suites, at the top of tests/: every other test file lives in the folder of its package
CROSS_CUTTING = {"test_bad_inputs", "test_citations", "test_cli", "test_io", "test_layout", "test_notebooks",
                 "test_pipeline_joints", "test_readme"}


def test_the_tests_mirror_the_packages():
    """A change's tests are found beside it: tests/<package>/ for cranelib/<package>/ (tests/studies/<study>/ for
    a study, tests/builder/ for book/builder/), and only the cross-cutting suites at the top."""
    tests = ROOT / "tests"
    top = {p.stem for p in tests.glob("test_*.py")}
    assert top <= CROSS_CUTTING, f"test files at the top of tests/ that belong in a package's folder: {sorted(top - CROSS_CUTTING)}"
    for path in sorted(tests.rglob("test_*.py")):
        folder = path.parent.relative_to(tests)
        if folder == Path("."):
            continue
        package = ROOT / "book" / "builder" if folder.parts == ("builder",) else PKG.joinpath(*folder.parts)
        assert (package / "__init__.py").is_file(), f"{path.relative_to(ROOT)}: no package {package.relative_to(ROOT)}"


def test_test_file_names_are_unique_across_the_folders():
    """The folders of tests/ share one import path (tests/conftest.py): a name given twice would shadow the other."""
    names = [p.name for p in (ROOT / "tests").rglob("test_*.py")]
    assert len(names) == len(set(names)), sorted({n for n in names if names.count(n) > 1})
