# @package _global_
# `make demo`: a restraining bolt from an English sentence on BabyAI-GoToRedBall, a few minutes of PPO.
defaults:
  - override /env: babyai
  - override /translator: lambda
  - override /bolt: open_box
env:
  id: BabyAI-GoToRedBall-v0
logger:
  experiment_name: demo
algo:
  total_frames: 100000
eval:
  episodes: 50
