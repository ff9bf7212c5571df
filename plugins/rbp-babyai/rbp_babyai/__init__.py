"""BabyAI for rbplatform: batched torchrl environments, fluent extractors and the Baby Language's meaning.

- :func:`rbp_babyai.env.make` — any ``BabyAI-*`` or ``MiniGrid-*`` id as one batched torchrl ``EnvBase``;
- :class:`rbp_babyai.fluents.BabyAIFluents` — the fluent-extractor factory and its vocabulary;
- :func:`rbp_babyai.semantics.instr_to_formula` — a level's instruction as an LTLf formula over those fluents.
"""
