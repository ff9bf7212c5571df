# @package _global_
# A source experiment on BabyAI-GoToRedBall: PPO with the bolt "pick_place" (see docs/experiments.md).
# The vanilla agent of the comparison: add bolt.reward=0 (the automaton still runs and is observed, but
# pays nothing), or use experiment=vanilla (no bolt at all).
defaults:
  - override /env: babyai
  - override /translator: lambda
  - override /bolt: pick_place
env:
  id: BabyAI-GoToRedBall-v0
logger:
  experiment_name: pick_place
algo:
  total_frames: 500000
