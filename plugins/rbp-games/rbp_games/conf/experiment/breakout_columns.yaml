# @package _global_
# Breakout 3x3 with the papers' bolt: remove the columns left to right (anchor: Sarsa(λ) reaches the maximum at ≈ 500–700 episodes with shaping, ≈ 1,300 without)
# rbp-train experiment=breakout_columns (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: breakout
  - override /fluents: breakout
  - override /translator: games
  - override /bolt: breakout_columns
  - override /agent: mlp
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: breakout_columns
