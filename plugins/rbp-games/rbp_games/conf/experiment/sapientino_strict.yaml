# @package _global_
# Sapientino (omnidirectional), the 7 colours bipped in order and nowhere else (anchor: solved at ≈ 450–530 episodes with shaping, never within 750 without)
# rbp-train experiment=sapientino_strict (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: sapientino
  - override /fluents: sapientino
  - override /translator: games
  - override /bolt: sapientino_strict
  - override /agent: mlp
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: sapientino_strict
