# CocktailParty (rbp-games' `cocktail_party` env): serve drinks and snacks to john and mary; who is a minor
# is drawn at each reset (probability 0.5) and hidden from the agent.
plugin: cocktail_party
id: cocktail-party
num_envs: 16
options:
  max_steps: 300
