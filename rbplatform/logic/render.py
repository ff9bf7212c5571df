"""DFAs for people: guards as formulas and as English, DOT/SVG/PNG, text, and the subgoal sequence.

English comes from a domain's vocabulary (:meth:`rbplatform.vocabulary.Vocabulary.describe`); without one an
atom reads as its words.

>>> from rbplatform.logic import compile_dfa
>>> from rbplatform.vocabulary import Vocabulary
>>> rooms = Vocabulary.from_atoms(["red", "blue"], english={"red": "be in the red room"})
>>> print(explain(compile_dfa("F(red & X F blue)"), rooms.describe))
I should be in the red room, then make blue true.
"""

from __future__ import annotations

import itertools
import shutil
import subprocess
from collections.abc import Callable, Sequence

from rbplatform.errors import RbpError

from .dfa import DFA

Cube = dict[str, bool]
Describe = Callable[[str], str]


class RenderError(RbpError):
    """Rendering needs graphviz's ``dot`` and it is missing or failed."""


# ------------------------------------------------------------------------------------------ guards


def simplify_cubes(cubes: Sequence[Cube]) -> list[Cube]:
    """Merge cubes that differ in one literal (``x & A | !x & A`` → ``A``) and drop subsumed ones."""
    cur = [dict(c) for c in cubes]
    changed = True
    while changed:
        changed = False
        for i in range(len(cur)):
            for j in range(i + 1, len(cur)):
                a, b = cur[i], cur[j]
                if a.keys() != b.keys():
                    continue
                diff = [k for k in a if a[k] != b[k]]
                if len(diff) == 1:
                    merged = {k: v for k, v in a.items() if k != diff[0]}
                    cur = [c for n, c in enumerate(cur) if n not in (i, j)] + [merged]
                    changed = True
                    break
            if changed:
                break
    # a cube whose literals include another cube's is redundant
    kept = [c for c in cur if not any(d is not c and d.items() <= c.items() and d != c for d in cur)]
    unique: list[Cube] = []
    for c in kept:
        if c not in unique:
            unique.append(c)
    return sorted(unique, key=lambda c: (len(c), sorted(c.items())))


def guard_formula(cubes: Sequence[Cube]) -> str:
    """A guard in formula syntax: ``a & !b | c`` (``true`` for every letter)."""
    cubes = simplify_cubes(cubes)
    if not cubes:
        return "false"
    if any(not c for c in cubes):
        return "true"
    return " | ".join(" & ".join(a if v else "!" + a for a, v in sorted(c.items())) for c in cubes)


def plain_words(atom: str) -> str:
    """An atom read as its words, for DFAs without a vocabulary: ``red_room`` -> "make red room true"."""
    return f"make {atom.replace('_', ' ')} true"


def guard_english(cubes: Sequence[Cube], describe: Describe = plain_words) -> str:
    """A guard in English: "be at the blue box and not be carrying the key", alternatives with "or"."""
    cubes = simplify_cubes(cubes)
    if not cubes:
        return "never"
    if any(not c for c in cubes):
        return "take any step"
    parts = [_cube_english(c, describe) for c in cubes]
    return parts[0] if len(parts) == 1 else "either " + ", or ".join(parts)


def _cube_english(cube: Cube, describe: Describe) -> str:
    pos = [describe(a) for a, v in sorted(cube.items()) if v]
    neg = ["not " + describe(a) for a, v in sorted(cube.items()) if not v]
    return " and ".join(pos + neg)


# ------------------------------------------------------------------------------- the task structure


def accepting_path(dfa: DFA) -> list[int] | None:
    """A run from the initial state to an accepting state that passes through as many strongly
    connected components as possible — one per subgoal — or None if no state accepts."""
    live = [q for q in range(dfa.num_states) if q not in set(dfa.dead)]
    if dfa.initial not in live:
        return None
    comp = _components(dfa, live)
    succ = {q: [t for t in dfa.successors(q) if t in comp] for q in live}
    accepting = set(dfa.accepting)
    # longest path in the condensation, counted in components, ending in an accepting component
    best: dict[int, tuple[int, int | None]] = {}  # component -> (length, next component)
    members: dict[int, list[int]] = {}
    for q in live:
        members.setdefault(comp[q], []).append(q)
    order = sorted(members)  # Tarjan numbers components in reverse topological order: sinks first
    for c in order:
        here = 0 if any(q in accepting for q in members[c]) else None
        choice: tuple[int, int | None] = (here, None) if here is not None else (-1, None)
        for q in members[c]:
            for t in succ[q]:
                d = comp[t]
                if d != c and best[d][0] >= 0 and best[d][0] + 1 > choice[0]:
                    choice = (best[d][0] + 1, d)
        best[c] = choice
    if best[comp[dfa.initial]][0] < 0:
        return None
    path = [dfa.initial]
    c = comp[dfa.initial]
    while best[c][1] is not None:
        nxt = best[c][1]
        q = path[-1]
        edge = next((t for t in succ[q] if comp[t] == nxt), None)
        if edge is None:  # leave the component from another of its states
            src = next(s for s in members[c] if any(comp[t] == nxt for t in succ[s]))
            path.append(src)
            edge = next(t for t in succ[src] if comp[t] == nxt)
        path.append(edge)
        c = nxt
    return path


def _components(dfa: DFA, live: list[int]) -> dict[int, int]:
    """Tarjan's strongly connected components of the live states (iterative)."""
    alive = set(live)
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    comp: dict[int, int] = {}
    stack: list[int] = []
    on_stack: set[int] = set()
    counter = 0
    for root in live:
        if root in index:
            continue
        work = [(root, iter([t for t in dfa.successors(root) if t in alive]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter([t for t in dfa.successors(w) if t in alive])))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                c = len(set(comp.values()))
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp[w] = c
                    if w == v:
                        break
    return comp


def subgoals(dfa: DFA) -> list[list[Cube]]:
    """The guards along :func:`accepting_path`, one list of cubes per step."""
    path = accepting_path(dfa)
    if path is None:
        return []
    return [dict(dfa.guards(q))[t] for q, t in itertools.pairwise(path)]


def explain(dfa: DFA, describe: Describe = plain_words) -> str:
    """The subgoal sequence in English: "I should <first>, then <second>." — a quick check of a
    translation's task structure before training."""
    if dfa.initial in dfa.accepting and not subgoals(dfa):
        return "Nothing to do: the task is already satisfied, and it stays so as long as nothing violates it."
    steps = [simplify_cubes(s) for s in subgoals(dfa)]
    if not steps:
        return "This task can never be satisfied."
    # "not yet" conditions — the negation of an atom that a later subgoal makes true — are left out
    for i, cubes in enumerate(steps):
        later = {a for s in steps[i + 1 :] for c in s for a, v in c.items() if v}
        trimmed = [{a: v for a, v in c.items() if v or a not in later} for c in cubes]
        steps[i] = simplify_cubes(trimmed)
    return "I should " + ", then ".join(guard_english(s, describe) for s in steps) + "."


# --------------------------------------------------------------------------------------- formats


def to_text(dfa: DFA, describe: Describe = plain_words) -> str:
    """A listing: states (with the obligation each stands for), marks, and guarded transitions."""
    lines = [
        f"{dfa.num_states} states over atoms {', '.join(dfa.atoms) or '(none)'}; initial {dfa.initial}; "
        f"accepting {list(dfa.accepting)}; dead {list(dfa.dead)}"
    ]
    for q in range(dfa.num_states):
        marks = [m for m, on in (("initial", q == dfa.initial), ("accepting", q in dfa.accepting)) if on]
        if q in dfa.dead:
            marks.append("dead")
        label = f"  {dfa.labels[q]}" if dfa.labels else ""
        lines.append(f"state {q}{' (' + ', '.join(marks) + ')' if marks else ''}:{label}")
        for target, cubes in dfa.guards(q):
            lines.append(f"  -> {target} on {guard_formula(cubes)}")
    lines.append(explain(dfa, describe))
    return "\n".join(lines) + "\n"


def to_dot(dfa: DFA, title: str | None = None) -> str:
    """Graphviz DOT: double circles accept, grey boxes are dead, edges carry their guards."""
    title = title if title is not None else (str(dfa.formula) if dfa.formula is not None else "DFA")
    out = [
        "digraph DFA {",
        "  rankdir=LR;",
        f"  label={_quote(title)}; labelloc=t;",
        '  node [fontname="Helvetica"]; edge [fontname="Helvetica", fontsize=10];',
        '  __start [shape=point, label=""];',
    ]
    accepting, dead = set(dfa.accepting), set(dfa.dead)
    for q in range(dfa.num_states):
        shape = "doublecircle" if q in accepting else "circle"
        style = ', style=filled, fillcolor="#dddddd"' if q in dead else ""
        tip = f", tooltip={_quote(dfa.labels[q])}" if dfa.labels else ""
        out.append(f"  {q} [shape={shape}{style}{tip}];")
    out.append(f"  __start -> {dfa.initial};")
    for q in range(dfa.num_states):
        for target, cubes in dfa.guards(q):
            out.append(f"  {q} -> {target} [label={_quote(guard_formula(cubes))}];")
    out.append("}")
    return "\n".join(out) + "\n"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def render_graphviz(dot: str, fmt: str = "svg") -> bytes:
    """Run graphviz's ``dot -T<fmt>`` on DOT text."""
    exe = shutil.which("dot")
    if exe is None:
        raise RenderError("graphviz's `dot` is not installed (apt-get install graphviz); use --format dot")
    proc = subprocess.run([exe, f"-T{fmt}"], input=dot.encode(), capture_output=True, timeout=60, check=False)
    if proc.returncode != 0:
        raise RenderError(f"dot -T{fmt} failed: {proc.stderr.decode(errors='replace').strip()}")
    return proc.stdout


def to_svg(dfa: DFA) -> str:
    return render_graphviz(to_dot(dfa), "svg").decode()


def to_png(dfa: DFA) -> bytes:
    return render_graphviz(to_dot(dfa), "png")
