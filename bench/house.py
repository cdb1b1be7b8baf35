"""The house's figures (issue 17): function lengths, flags in the library's strings, Examples.

Printed, for the package's own modules (the stage folders, ``core/`` and ``app/``;
not ``tests/`` or ``bench/``):

* the longest functions outside the numba kernels (``_kernels.py``), in lines of
  code without the docstring and in lines with it, and how many are over 80;
* the command-line flags (``--name``) spelled in string literals outside
  ``cli/``, and in docstrings (``tokenize``: a string token is a literal, a
  triple-quoted one a docstring);
* the public functions and classes (the packages' ``__all__``) with a numpydoc
  Examples section.

Run: ``python bench/house.py [--list]`` in the checkout, with planetvib installed.
Nothing here is timed.
"""
from __future__ import annotations

import argparse
import ast
import importlib
import inspect
import io
import re
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DIRS = ("core", "sim", "data", "features", "detect", "app", "cli")
PUBLIC = ("planetvib", "planetvib.vocab", "planetvib.encoders", "planetvib.labels", "planetvib.errors",
          "planetvib.sim", "planetvib.data", "planetvib.features", "planetvib.detect", "planetvib.app")
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]+")


def _files(dirs):
    for d in dirs:
        yield from sorted((ROOT / d).rglob("*.py"))


def lengths() -> list[tuple[int, int, str]]:
    """(code lines, lines, where) of every function outside the kernels, longest first."""
    rows = []
    for p in _files(PACKAGE_DIRS):
        if p.name == "_kernels.py":
            continue
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                total = n.end_lineno - n.lineno + 1
                first = n.body[0]
                doc = (first.end_lineno - first.lineno + 1 if isinstance(first, ast.Expr)
                       and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str) else 0)
                rows.append((total - doc, total, f"{p.relative_to(ROOT)}:{n.lineno} {n.name}"))
    return sorted(rows, reverse=True)


def flags() -> tuple[list[tuple[str, int, str]], int]:
    """The flags in string literals outside cli/ (where, line, flag), and the count in docstrings."""
    literal, docs = [], 0
    for p in _files([d for d in PACKAGE_DIRS if d != "cli"]):
        for t in tokenize.generate_tokens(io.StringIO(p.read_text()).readline):
            if t.type != tokenize.STRING:
                continue
            found = FLAG.findall(t.string)
            if t.string.lstrip("rbuRBU").startswith(('"""', "'''")):
                docs += len(found)
            else:
                literal += [(str(p.relative_to(ROOT)), t.start[0], f) for f in found]
    return literal, docs


def examples() -> dict[str, bool]:
    """Each public function and class -> whether its docstring has an Examples section."""
    out = {}
    for pkg in PUBLIC:
        mod = importlib.import_module(pkg)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                doc = inspect.getdoc(obj) or ""
                out.setdefault(f"{obj.__module__}.{obj.__qualname__}", "Examples\n--------" in doc)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--list", action="store_true", help="list the flags found and the objects without Examples")
    args = ap.parse_args(argv)
    rows = lengths()
    print(f"functions outside the kernels: {len(rows)}; over 80 code lines: {sum(r[0] > 80 for r in rows)}; "
          f"over 80 lines with their docstring: {sum(r[1] > 80 for r in rows)}")
    for code, total, where in rows[:5]:
        print(f"  {code:4d} code lines ({total} with the docstring)  {where}")
    literal, docs = flags()
    stages = [x for x in literal if not x[0].startswith("app/")]
    print(f"flags in string literals outside cli/: {len(literal)} ({len(stages)} in the stages and core, "
          f"{len(literal) - len(stages)} in app/); in docstrings: {docs}")
    ex = examples()
    print(f"public functions and classes with an Examples section: {sum(ex.values())} of {len(ex)}")
    if args.list:
        for where, line, flag in literal:
            print(f"  flag {flag} at {where}:{line}")
        for name, has in sorted(ex.items()):
            if not has:
                print(f"  no Examples: {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
