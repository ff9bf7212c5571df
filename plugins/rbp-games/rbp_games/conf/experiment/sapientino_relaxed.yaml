# @package _global_
# Sapientino (omnidirectional), the 7 colours bipped in order, anything in between
# rbp-train experiment=sapientino_relaxed (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: sapientino
  - override /fluents: sapientino
  - override /translator: games
  - override /bolt: sapientino_relaxed
  - override /agent: mlp
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: sapientino_relaxed
