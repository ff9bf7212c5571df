"""Evaluation GIFs: the first episodes of one sub-environment, captioned with its mission and automata.

Frames come from the environment's optional ``render_frames`` hook (:mod:`rbplatform.envs`); an
environment without it is evaluated as usual and records nothing (:class:`Recorder` says so).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tensordict import TensorDictBase

from rbplatform import envs
from rbplatform.errors import RbpError
from rbplatform.keys import AUTOMATON_STATE

CAPTION_HEIGHT = 34


class Recorder:
    """Films sub-environment 0 of ``env`` for its first ``episodes`` episodes."""

    def __init__(self, env: Any, episodes: int):
        self.env = env
        self.episodes = episodes if envs.hook(env, "render_frames") is not None else 0
        self.frames: list[np.ndarray] = []

    def observe(self, td: TensorDictBase, episodes_done: int, caption: str | None = None) -> None:
        """Film row 0 of ``td`` if its episode is one of the first ``episodes``."""
        if episodes_done >= self.episodes:
            return
        picture = envs.frame(self.env, td)
        if caption is None:
            caption = envs.mission(self.env, td)
            if AUTOMATON_STATE in td.keys():  # noqa: SIM118 (a TensorDict has no __contains__)
                caption += f"\nautomaton state {td[AUTOMATON_STATE][0].tolist()}"
        self.frames.append(captioned(picture, caption))


def require_frames(env: Any, env_plugin: str) -> None:
    """Raise a clear error when a GIF is asked of an environment that cannot draw itself."""
    if envs.hook(env, "render_frames") is None:
        raise RbpError(
            f"cannot record a GIF: the {env_plugin!r} environment has no render_frames hook "
            "(docs/architecture.md, environment contract); drop --gif"
        )


def captioned(frame: np.ndarray, text: str) -> np.ndarray:
    """``frame`` under a white band with up to two lines of ``text``."""
    from PIL import Image, ImageDraw

    img = Image.new("RGB", (frame.shape[1], frame.shape[0] + CAPTION_HEIGHT), "white")
    img.paste(Image.fromarray(frame.astype(np.uint8)), (0, CAPTION_HEIGHT))
    draw = ImageDraw.Draw(img)
    for i, line in enumerate(text.split("\n")[:2]):
        draw.text((4, 2 + 15 * i), line, fill="black")
    return np.asarray(img)


def save_gif(frames: list[np.ndarray], path: str | Path, fps: int = 4) -> Path | None:
    """Write ``frames`` as a looping GIF (None when there are no frames)."""
    if not frames:
        return None
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, frames, duration=1000 / fps, loop=0)
    return path


def film_plan(episode: Any, actions: Sequence[int], automata: Sequence[Any], title: str) -> list[np.ndarray]:
    """``actions`` replayed on a fresh planning ``episode`` (:mod:`rbplatform.planning`; it draws itself
    with an optional ``frame()`` hook), each frame captioned with ``title`` and the automata's states after
    that step, the way evaluation GIFs show them."""
    from rbplatform.planning import replay

    frame = getattr(episode, "frame", None)
    if frame is None:
        raise RbpError("cannot record a GIF: this environment's planning episodes have no frame() hook")
    columns = [[episode.atoms.index(a) for a in dfa.atoms] for dfa in automata]
    states = [dfa.initial for dfa in automata]

    def caption(step: int) -> str:
        done = all(q in dfa.accepting for q, dfa in zip(states, automata, strict=True))
        return f"{title}\nstep {step}: automaton state {states}" + (" (accepting)" if done else "")

    first = frame()
    title = title if len(title) <= first.shape[1] // 6 else title[: first.shape[1] // 6 - 1] + "…"
    frames = [captioned(first, caption(0))]
    for t, out in enumerate(replay(episode, actions), 1):
        states = [
            dfa.next_state(q, {a for a, i in zip(dfa.atoms, cols, strict=True) if out.fluents[i]})
            for dfa, q, cols in zip(automata, states, columns, strict=True)
        ]
        frames.append(captioned(frame(), caption(t)))
    return frames
