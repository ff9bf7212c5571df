# @package _global_
# Breakout 4x4, columns left to right (anchor: ≈ 1,500–1,800 episodes with shaping, ≈ 5,100 without)
# rbp-train experiment=breakout_columns_4x4 (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: breakout
  - override /fluents: breakout
  - override /translator: games
  - override /bolt: breakout_columns_4x4
  - override /agent: mlp
env:
  id: breakout-4x4
  options:
    max_steps: 2000
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: breakout_columns_4x4
