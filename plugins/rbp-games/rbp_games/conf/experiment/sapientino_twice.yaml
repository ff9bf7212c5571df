# @package _global_
# Sapientino: each colour bipped twice, in order, on distinct cells, nowhere else (RLgames' variant)
# rbp-train experiment=sapientino_twice (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: sapientino
  - override /fluents: sapientino
  - override /translator: games
  - override /bolt: sapientino_twice
  - override /agent: mlp
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: sapientino_twice
