# a plain MLP actor-critic over the numeric observations (+ the automaton one-hot)
plugin: mlp
options:
  hidden: 64
  layers: 2
  in_keys: null     # the observation keys to read (null: every observation; see docs/training.md)
  as_float: []      # integer keys read as plain numbers instead of one-hot
