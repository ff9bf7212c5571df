"""The tensordict keys that the environments, the bolts, the agents and training share, named once.

The environment contract writes :data:`FLUENTS` (only when given a fluent extractor) and :data:`SUCCESS`;
the :class:`~rbplatform.transform.BoltTransform` consumes the fluents and writes :data:`BOLT_OUTPUTS`;
training reads :data:`BOLT_POSSIBLE` when the fluents plugin can tell whether a level allows a bolt.
Agents read observations, :data:`AUTOMATON_ONEHOT` and, under a shield, :data:`ACTION_MASK` — never
:data:`NOT_FOR_AGENTS`.
"""

from __future__ import annotations

FLUENTS = "fluents"  # bool [..., k]: the bolts' atoms after each step (the environment, from its extractor)
SUCCESS = "success"  # bool [..., 1]: the level's own success signal (the environment)

AUTOMATON_STATE = "automaton_state"  # int64 [..., n_bolts]: each bolt's mixed-radix state
AUTOMATON_ONEHOT = "automaton_onehot"  # float [..., Σ states]: the bolts' one-hots (what agents read)
BOLT_REWARD = "bolt_reward"  # float [..., n_bolts]: each bolt's reward of this transition
BOLT_SATISFIED = "bolt_satisfied"  # bool [..., n_bolts]: every rule of the bolt accepts
BOLT_VIOLATED = "bolt_violated"  # bool [..., n_bolts]: some rule of the bolt is in a dead state
BOLT_OUTPUTS = (AUTOMATON_STATE, AUTOMATON_ONEHOT, BOLT_REWARD, BOLT_SATISFIED, BOLT_VIOLATED)
BOLT_POSSIBLE = "bolt_possible"  # bool [..., n_bolts]: the episode's level can satisfy the bolt

ACTION_MASK = "action_mask"  # bool [..., n_actions]: the actions a shield allows (rbplatform.shield)

RECURRENT_STATE = "recurrent_state"  # a recurrent agent's state before this step's observation
IS_INIT = "is_init"  # torchrl's InitTracker: True on the first step of an episode

# conventional observation keys of image-based environments (BabyAI/MiniGrid), read by the image agents
IMAGE = "image"  # uint8 [..., H, W, 3]
MISSION = "mission"  # int64 [..., L]: the instruction's token ids, 0 = padding

NOT_FOR_AGENTS = frozenset(
    {FLUENTS, SUCCESS, AUTOMATON_STATE, BOLT_REWARD, BOLT_SATISFIED, BOLT_VIOLATED, BOLT_POSSIBLE}
)
