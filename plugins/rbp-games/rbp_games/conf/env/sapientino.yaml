# Sapientino (rbp-games' `sapientino` env): 5x7 cells, 7 colours x 3 tokens; env.id=sapientino-differential
# for differential drive. RLgames' episode limit, rows·columns·10 = 350 actions; the gym package's costs.
plugin: sapientino
id: sapientino
num_envs: 16
options:
  max_steps: 350
