"""The Rust core's module graph (ARCHITECTURE.md, "Layers"): no two files of
``crates/smest-core/src`` import each other, directly or through others.

An edge is a ``crate::``/``super::``/``self::`` path in code (comments and ``#[cfg(test)] mod
tests`` blocks are left out) that names another file's module; a module and its parent or
children are not edges (``mod.rs`` declares and re-exports its children)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "crates" / "smest-core" / "src"
PATH = re.compile(r"\b((?:crate|super|self)(?:::\w+)+)")


def _module(path: Path) -> tuple[str, ...]:
    parts = path.relative_to(SRC).with_suffix("").parts
    if parts[-1] in ("mod", "lib"):
        parts = parts[:-1]
    return tuple(parts)


def _code(path: Path) -> str:
    text = re.sub(r"//[^\n]*", "", path.read_text())
    return re.sub(r"#\[cfg\(test\)\]\s*mod tests\s*\{.*", "", text, flags=re.S)


def module_graph() -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    """Module -> the other modules its code names."""
    files = {_module(p): _code(p) for p in SRC.rglob("*.rs")}
    graph: dict[tuple[str, ...], set[tuple[str, ...]]] = {m: set() for m in files}
    for mod, code in files.items():
        for path in PATH.findall(code):
            parts = path.split("::")
            base = [] if parts[0] == "crate" else list(mod)
            rest = parts[1:] if parts[0] == "crate" else parts
            while rest and rest[0] in ("super", "self"):
                base = base[:-1] if rest[0] == "super" else base
                rest = rest[1:]
            full = base + rest
            target = next(
                (tuple(full[:k]) for k in range(len(full), 0, -1) if tuple(full[:k]) in files),
                None,
            )
            related = target is None or target[: len(mod)] == mod or mod[: len(target)] == target
            if not related:
                graph[mod].add(target)
    return graph


def cycles(graph: dict[tuple[str, ...], set[tuple[str, ...]]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict = {}
    low: dict = {}
    stack: list = []
    on: set = set()
    found: list[list[str]] = []

    def visit(v: tuple[str, ...]) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append("::".join(w))
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


@pytest.mark.skipif(not SRC.is_dir(), reason="the Rust sources are not beside the tests")
def test_no_import_cycles_among_core_files():
    graph = module_graph()
    assert len(graph) > 50  # the walk found the core
    assert sum(len(e) for e in graph.values()) > 100  # and its edges
    assert cycles(graph) == []


def test_the_cycle_check_can_fail():
    a, b, c = ("sets", "a"), ("sets", "b"), ("linalg",)
    assert cycles({a: {b}, b: {a, c}, c: set()}) == [["sets::a", "sets::b"]]
    assert cycles({a: {c}, b: {c}, c: set()}) == []
