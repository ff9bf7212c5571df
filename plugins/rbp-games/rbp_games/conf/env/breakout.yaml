# Breakout of the restraining-bolt papers (rbp-games' `breakout` env): rbp-train env=breakout env.id=breakout-4x4
# The papers' bolt runs: features (ball x, ball y, ball direction, paddle x), base reward -1 for a lost
# ball and 0 otherwise, 30 paddle hits without a brick or 500·cols actions end the episode (RLgames).
plugin: breakout
id: breakout-3x3
num_envs: 16
options:
  features: papers
  brick_reward: 0.0
  step_reward: 0.0
  game_over_reward: -1.0
  max_idle_hits: 30
  max_steps: 1500
