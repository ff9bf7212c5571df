"""The meaning of the Baby Language: a level's instruction objects as an LTLf formula over BabyAI fluents.

minigrid's verifier checks a clause from the step its sequence reaches it (every step for a lone clause,
both halves of "and" together, the second half of "then"/"after you" from the step the first half completes)
and the clause completes at the first checked step where its condition holds:

=====================  ==========================  ==================================================
clause                 completes when              formula, with ψ what must follow from completion
=====================  ==========================  ==================================================
go to ``d``            ``at_d``                    ``F (at_d & ψ)``
pick up ``d``          ``picked_up_d``             ``F (picked_up_d & ψ)``
open ``d``             ``opened_d``                ``F (opened_d & ψ)``
put ``m`` next to      ``put_m_next_to_f`` at a    ``X F (put_m_next_to_f & ψ)`` — the verifier only
``f``                  later step than the first   counts a drop when it saw the object carried at the
                       checked one                 step before, which it has not at the first check
A and B                both, in any order          ``[A](ψ) & [B](ψ)``
A, then B              A, then B from then on      ``[A]([B](ψ))``
A after you B          B, then A from then on      ``[B]([A](ψ))``
=====================  ==========================  ==================================================

and a mission is ``[I](true)``. Every ``ψ`` built this way holds at a step whenever it holds at a later one,
so "some completion of A followed by ψ" is the same as "ψ from A's first completion": the formula's first
accepting step is exactly the step where the verifier reports success. The one step it cannot see is a
``pickup`` pressed while already holding a matching object exactly when a sequence reaches a pick-up clause
(the verifier counts it; ``picked_up_d`` is a real pick-up).

The ``strict`` clauses of the ``…Debug`` levels also *fail* on a wrong door or object; a failure ends the
episode without success, so the formula (the success condition) still first accepts exactly at success.
"""

from __future__ import annotations

from typing import Any

from rbp_babyai.vocabulary import atom_name
from rbplatform.errors import RbpError
from rbplatform.vocabulary import ObjectDescription


def describe(obj_desc: Any) -> ObjectDescription:
    """A verifier ``ObjDesc`` as an :class:`ObjectDescription` (an untyped one is ``object``)."""
    return ObjectDescription(obj_desc.type or "object", obj_desc.color, obj_desc.loc)


def clause_atom(instr: Any) -> str:
    """The event (or, for go-to, state) atom whose truth completes an action clause."""
    from minigrid.envs.babyai.core import verifier as v

    if isinstance(instr, v.GoToInstr):
        return atom_name("at", describe(instr.desc))
    if isinstance(instr, v.PickupInstr):
        return atom_name("picked_up", describe(instr.desc))
    if isinstance(instr, v.OpenInstr):
        return atom_name("opened", describe(instr.desc))
    if isinstance(instr, v.PutNextInstr):
        return atom_name("put_next_to", describe(instr.desc_move), describe(instr.desc_fixed))
    raise RbpError(
        f"no fluent for instruction {type(instr).__name__}: expected GoTo, Pickup, Open or PutNext"
    )


def _meaning(instr: Any, then: str | None) -> str:
    from minigrid.envs.babyai.core import verifier as v

    if isinstance(instr, v.AndInstr):
        return f"({_meaning(instr.instr_a, then)} & {_meaning(instr.instr_b, then)})"
    if isinstance(instr, v.BeforeInstr):
        return _meaning(instr.instr_a, _meaning(instr.instr_b, then))
    if isinstance(instr, v.AfterInstr):
        return _meaning(instr.instr_b, _meaning(instr.instr_a, then))
    atom = clause_atom(instr)
    body = atom if then is None else f"({atom} & {then})"
    return f"X F {body}" if isinstance(instr, v.PutNextInstr) else f"F {body}"


def instr_to_formula(instr: Any) -> str:
    """The LTLf formula (rbplatform syntax) whose first accepting step is the step ``instr`` succeeds.

    >>> from minigrid.envs.babyai.core.verifier import BeforeInstr, GoToInstr, ObjDesc, PickupInstr
    >>> instr_to_formula(BeforeInstr(GoToInstr(ObjDesc("door", "red")), PickupInstr(ObjDesc("ball"))))
    'F (at_red_door & F picked_up_ball)'
    """
    return _meaning(instr, None)
