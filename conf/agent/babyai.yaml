# BabyAI-style actor-critic: cell bag-of-words + CNN, GRU over the instruction, FiLM, automaton one-hot
plugin: babyai
options:
  channels: 32
  film_layers: 2
  word_dim: 32
  text_dim: 128
  head_hidden: 64
  embedding_dim: 128
  memory: 0         # >0: a GRU memory of that size after the embedding (the BabyAI agents are recurrent)
