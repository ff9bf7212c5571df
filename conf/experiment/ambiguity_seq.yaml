# @package _global_
# A source experiment on BabyAI-GoToRedBall: PPO with the bolt "ambiguity_seq" (see docs/experiments.md).
# The vanilla agent of the comparison: add bolt.reward=0 (the automaton still runs and is observed, but
# pays nothing), or use experiment=vanilla (no bolt at all).
defaults:
  - override /env: babyai
  - override /translator: lambda
  - override /bolt: ambiguity_seq
env:
  id: BabyAI-GoToRedBall-v0
logger:
  experiment_name: ambiguity_seq
algo:
  total_frames: 500000
