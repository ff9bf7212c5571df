# a plain MLP actor-critic over the numeric observations (+ the automaton one-hot)
plugin: mlp
options:
  hidden: 64
  layers: 2
