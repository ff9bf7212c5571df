# @package _global_
# pick_place where it is learned (docs/experiments.md): 256-step GoToRedBall episodes, so the key, the box
# and the drop fit before the mission ends them, and a bolt reward of 5 paid by potential-based shaping,
# large enough that PPO does not give the bolt up for the mission (at reward 1 it does).
defaults:
  - pick_place
env:
  options:
    max_steps: 256
bolt:
  reward_mode: shaping
  reward: 5.0
logger:
  experiment_name: pick_place_long
algo:
  total_frames: 300000
