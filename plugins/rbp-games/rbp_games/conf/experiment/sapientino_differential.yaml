# @package _global_
# Sapientino with differential drive, the strict 7-colour bolt
# rbp-train experiment=sapientino_differential (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: sapientino
  - override /fluents: sapientino
  - override /translator: games
  - override /bolt: sapientino_strict
  - override /agent: mlp
env:
  id: sapientino-differential
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: sapientino_differential
