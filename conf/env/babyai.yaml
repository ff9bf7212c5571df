# a BabyAI level through the rbp-babyai plugin (any BabyAI-* or MiniGrid-* id)
plugin: babyai
id: BabyAI-GoToRedBall-v0
num_envs: 16
options: {}
