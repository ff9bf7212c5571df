# @package _global_
# The vanilla agent: PPO on BabyAI-GoToRedBall with no bolt.
defaults:
  - override /env: babyai
  - override /bolt: none
env:
  id: BabyAI-GoToRedBall-v0
logger:
  experiment_name: vanilla
algo:
  total_frames: 500000
