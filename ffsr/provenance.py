"""Which source files a piece of code runs: the transitive imports of a module inside given packages.

Read from the source (``ast``), not from ``sys.modules``, so the answer does not depend on what else the
process happened to import; imports inside functions count, and a package's ``__init__`` counts when it
holds code. The Monte Carlo store hashes the closure of the episode code (so editing the report reruns
no episode), and ``tests/test_dvc.py`` checks each stage's dvc deps against the closure of its module.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
from pathlib import Path
from typing import Iterable

ROOT = Path(__file__).resolve().parent.parent   # the checkout: ffsr/ and pipelines/ live here


def _has_code(path: Path) -> bool:
    return _source_has_code(path.read_text())


@functools.lru_cache(maxsize=4096)
def _source_has_code(source: str) -> bool:
    body = ast.parse(source).body
    return any(not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)) for n in body)


@functools.lru_cache(maxsize=4096)
def _imported_names(source: str) -> tuple[str, ...]:
    """Every module name a source imports absolutely (``from m import a`` gives m and m.a), in order; parsed once
    per distinct source (the closures of many stages share most files)."""
    names: list[str] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
    return tuple(names)


@functools.cache
def package_root(package: str) -> Path | None:
    """The folder holding top-level package ``package`` (found without importing it), or None."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations))).resolve().parent


def module_file(module: str) -> Path | None:
    """The source file of ``module`` (a package's ``__init__.py``), or None outside a findable package."""
    root = package_root(module.split(".")[0])
    if root is None:
        return None
    base = root / module.replace(".", "/")
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def top_package(path: Path) -> str | None:
    """The top-level package a source file belongs to (the outermost folder with an ``__init__.py``)."""
    path = Path(path).resolve()
    top = None
    for parent in path.parents:
        if (parent / "__init__.py").is_file():
            top = parent.name
        else:
            break
    return top


def import_closure(files: Iterable[Path], packages: Iterable[str] = ("ffsr", "pipelines")) -> set[Path]:
    """``files`` and every file of ``packages`` (top-level package names) they import, transitively."""
    packages = tuple(packages)
    seen: set[Path] = set()
    todo = [Path(f).resolve() for f in files]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in _imported_names(path.read_text()):
            if name.split(".")[0] not in packages:
                continue
            parts = name.split(".")
            for i in range(1, len(parts) + 1):   # a package's __init__ runs on import
                f = module_file(".".join(parts[:i]))
                if f is not None and (f.name != "__init__.py" or _has_code(f)):
                    todo.append(f.resolve())
    return seen


def digest(files: Iterable[Path], root: Path = ROOT) -> str:
    """One sha256 of the files' paths (relative to ``root`` where they lie under it) and bytes, in sorted order."""
    h = hashlib.sha256()
    for f in sorted(Path(p).resolve() for p in files):
        try:
            name = f.relative_to(Path(root).resolve()).as_posix()
        except ValueError:
            name = f.as_posix()
        h.update(name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()
