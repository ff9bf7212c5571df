"""Hypothesis strategies shared by the logic tests."""

from __future__ import annotations

from collections.abc import Sequence

from hypothesis import strategies as st

from rbplatform.logic import syntax as s


def formulas(atoms: Sequence[str], max_leaves: int = 10, regex_leaves: int = 4):
    """Random LTLf/LDLf formulas over ``atoms``: every operator, constants, tests and stars."""
    leaf = st.sampled_from([s.atom(x) for x in atoms] + [s.true, s.false, s.last])
    prop = st.recursive(
        st.sampled_from([s.atom(x) for x in atoms] + [s.true]),
        lambda ch: st.one_of(st.builds(s.Not, ch), st.builds(s.And, ch, ch), st.builds(s.Or, ch, ch)),
        max_leaves=3,
    )

    def extend(ch):
        regex = st.recursive(
            st.one_of(st.builds(s.prop, prop), st.builds(s.test, ch)),
            lambda r: st.one_of(st.builds(s.seq, r, r), st.builds(s.choice, r, r), st.builds(s.star, r)),
            max_leaves=regex_leaves,
        )
        unary = st.sampled_from([s.Not, s.X, s.WX, s.F, s.G])
        binary = st.sampled_from([s.And, s.Or, s.Implies, s.Equiv, s.U, s.R])
        modal = st.sampled_from([s.diamond, s.box])
        return st.one_of(
            st.builds(lambda op, x: op(x), unary, ch),
            st.builds(lambda op, x, y: op(x, y), binary, ch, ch),
            st.builds(lambda op, r, x: op(r, x), modal, regex, ch),
        )

    return st.recursive(leaf, extend, max_leaves=max_leaves)
