# the MiniGrid baselines' CNN actor-critic (rl-starter-files / torch-ac): 3 small convolutions, tanh heads
plugin: minigrid
options:
  text: false      # true: a GRU over the instruction joined to the embedding (the baselines' --text)
  head_hidden: 64
