"""Byte-level mutations of a file, shared by the fuzzing tests (test_hardening.py, test_fuzz_deep.py).

Loaded by path (the suite runs with --import-mode=importlib, which leaves tests/ off sys.path).
"""
from __future__ import annotations

from hypothesis import strategies as st

_OPS = st.one_of(
    st.tuples(st.just("truncate"), st.floats(0.0, 1.0, exclude_max=True)),
    st.tuples(st.just("flip"), st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(1, 255)),
                                        min_size=1, max_size=8)),
    st.tuples(st.just("insert"), st.floats(0.0, 1.0), st.binary(min_size=1, max_size=64)),
    st.tuples(st.just("delete"), st.floats(0.0, 1.0, exclude_max=True), st.integers(1, 64)),
)
#: one to three mutations: truncate at a fraction of the length, flip bytes (xor), insert bytes,
#: delete a range; drawn as a small plan so that hypothesis reports it, not the whole file
MUTATIONS = st.lists(_OPS, min_size=1, max_size=3)


def _mutate(data: bytes, plan) -> bytes:
    b = bytearray(data)
    for op, *args in plan:
        n = len(b)
        if op == "truncate":
            b = b[: int(args[0] * n)]
        elif op == "flip" and n:
            for where, mask in args[0]:
                b[int(where * n)] ^= mask
        elif op == "insert":
            i = int(args[0] * n)
            b[i:i] = args[1]
        elif op == "delete" and n:
            i = int(args[0] * n)
            del b[i: i + args[1]]
    return bytes(b)
