"""The Examples sections of the package's docstrings run, as doctests, in the test suite (issue 17).

Every module of the installed ``planetvib`` package is imported and its
docstrings' examples are run with :mod:`doctest`; a module whose examples
fail fails here with doctest's report.  Modules without examples are
counted, not tested, so that a module losing all its examples shows up in
the count below.
"""
from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import planetvib


#: The stage packages: each is its own folder mapped into the namespace (pyproject.toml), so a walk
#: of planetvib.__path__ (core/) alone does not find them.
STAGES = ("sim", "features", "data", "detect", "app", "cli")


def _modules() -> list[str]:
    names = set()
    for pkg in ["planetvib"] + [f"planetvib.{s}" for s in STAGES]:
        mod = importlib.import_module(pkg)
        names.add(pkg)
        for info in pkgutil.walk_packages(mod.__path__, prefix=pkg + "."):
            if info.name.split(".")[-1] != "__main__":
                names.add(info.name)
    return sorted(names)


def _with_examples() -> list[str]:
    finder = doctest.DocTestFinder()
    out = []
    for name in _modules():
        mod = importlib.import_module(name)
        # an example marked +SKIP (one that needs a file or a long run) does not count
        if any(not ex.options.get(doctest.SKIP) for t in finder.find(mod, name) for ex in t.examples):
            out.append(name)
    return out


WITH_EXAMPLES = _with_examples()


def test_there_are_examples_to_run():
    # 7 modules had runnable examples when this test was written; fewer means examples were lost
    assert len(WITH_EXAMPLES) >= 7


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_the_examples_of_a_module_pass(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=True,
                          verbose=False)
    assert res.attempted > 0
    assert res.failed == 0, f"{res.failed} of {res.attempted} examples of {name} failed (doctest's report above)"


#: The packages whose ``__all__`` is the public API.
PUBLIC = ("planetvib", "planetvib.vocab", "planetvib.encoders", "planetvib.labels", "planetvib.errors",
          "planetvib.sim", "planetvib.data", "planetvib.features", "planetvib.detect", "planetvib.app")


def _public_objects():
    import inspect
    seen = {}
    for pkg in PUBLIC:
        mod = importlib.import_module(pkg)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                seen.setdefault(f"{obj.__module__}.{obj.__qualname__}", obj)
    return seen


def test_every_public_function_and_class_has_an_examples_section():
    """numpydoc's Examples on every public function and class (issue 17, item 5), with at least
    one example: a runnable one, or one marked +SKIP that shows a call of minutes."""
    finder = doctest.DocTestFinder(recurse=False)
    lacking = []
    for where, obj in _public_objects().items():
        doc = obj.__doc__ or ""
        tests = finder.find(obj, where)
        if "Examples\n    --------" not in doc and "Examples\n--------" not in doc or not any(t.examples for t in tests):
            lacking.append(where)
    assert not lacking, f"{len(lacking)} public functions or classes without an Examples section: {lacking}"


def test_most_examples_run():
    """A skipped example shows a call, but does not check it: at most one public object in ten
    may have only skipped examples (the long jobs: training, a demo, a study)."""
    finder = doctest.DocTestFinder(recurse=False)
    objs = _public_objects()
    only_skipped = [w for w, o in objs.items()
                    if all(ex.options.get(doctest.SKIP) for t in finder.find(o, w) for ex in t.examples)]
    assert len(only_skipped) <= len(objs) // 10, only_skipped
