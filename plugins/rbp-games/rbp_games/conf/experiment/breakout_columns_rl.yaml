# @package _global_
# Breakout 3x3, columns right to left
# rbp-train experiment=breakout_columns_rl (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: breakout
  - override /fluents: breakout
  - override /translator: games
  - override /bolt: breakout_columns_rl
  - override /agent: mlp
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: breakout_columns_rl
