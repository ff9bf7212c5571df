"""rbp-learn: restraining bolts learned from traces, as ``rbplatform.learners`` plugins.

``rpni`` and ``edsm`` (passive state merging, aalpy), ``sat`` (a minimal consistent DFA by SAT,
dfa-identify) and ``lstar`` (Angluin's L*, aalpy, asking an oracle). Each is ``factory(**options)`` returning
a learner whose ``learn(sample, atoms, domain)`` gives a complete DFA (see :mod:`rbplatform.learning`).
"""
