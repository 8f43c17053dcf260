"""The crane of a chapter reaches every study it calls: each call, in any chapter, of a library function that takes
``inputs`` (the InputDistribution of the chapter's crane block, its ``sigma`` included) passes it, so that no study
falls back to the paper's scatter unseen (as chapter 11's tail study and band check once did)."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "book").glob("*.ipynb"))


def _code(path):
    nb = nbformat.read(path, as_version=4)
    return "\n".join(c.source for c in nb.cells if c.cell_type == "code" and not c.source.lstrip().startswith("%"))


def _imports(tree) -> dict:
    """The notebook's imports, executed: alias -> module or object."""
    ns: dict = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            exec(compile(ast.Module(body=[node], type_ignores=[]), "<imports>", "exec"), ns)
    return ns


def _resolve(func, ns):
    """The object a call's ``func`` names (``alias.attr.attr`` or a bare imported name), or None."""
    names = []
    while isinstance(func, ast.Attribute):
        names.append(func.attr)
        func = func.value
    if not isinstance(func, ast.Name) or func.id not in ns:
        return None
    obj = ns[func.id]
    for n in reversed(names):
        obj = getattr(obj, n, None)
        if obj is None:
            return None
    return obj


def _inputs_position(obj):
    """The position of a cranelib callable's ``inputs`` parameter (a large number where it is keyword-only), or
    None where it takes none."""
    if not callable(obj) or not getattr(obj, "__module__", "").startswith("cranelib"):
        return None
    try:
        params = list(inspect.signature(obj).parameters.values())
    except (TypeError, ValueError):
        return None
    for i, prm in enumerate(params):
        if prm.name == "inputs":
            return i if prm.kind in (prm.POSITIONAL_ONLY, prm.POSITIONAL_OR_KEYWORD) else 10**6
    return None


def _takes_inputs(obj) -> bool:
    return _inputs_position(obj) is not None


def _passes_inputs(node, obj) -> bool:
    return any(k.arg in ("inputs", None) for k in node.keywords) or len(node.args) > _inputs_position(obj) \
        or any(isinstance(a, ast.Starred) for a in node.args)


def _calls_without_inputs(path):
    tree = ast.parse(_code(path))
    ns = _imports(tree)
    missing, seen = [], 0
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            obj = _resolve(node.func, ns)
            if _takes_inputs(obj):
                seen += 1
                if not _passes_inputs(node, obj):
                    missing.append(f"{path.name}:{node.lineno} {ast.unparse(node.func)}(...)")
    return missing, seen


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_study_a_chapter_calls_gets_the_chapters_inputs(path):
    missing, _ = _calls_without_inputs(path)
    assert not missing, "calls that would sample the paper's scatter instead of the chapter's crane: " + ", ".join(missing)


def test_the_check_sees_chapter_11s_tail_study_and_band_check():
    """The check is not vacuous: it finds chapter 11's studies, and it would flag them without ``inputs=``."""
    path = ROOT / "book" / "11_uq.ipynb"
    _, seen = _calls_without_inputs(path)
    assert seen >= 2
    text = _code(path).replace("inputs=inputs, scheme=scheme))", "scheme=scheme))")
    tree = ast.parse(text)
    ns = _imports(tree)
    flagged = [ast.unparse(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call) and _takes_inputs(_resolve(n.func, ns))
               and not any(k.arg == "inputs" for k in n.keywords)]
    assert "tails.tail_study" in flagged
