# @package _global_
# CocktailParty: serve everyone; the bolt asks exactly one drink and one snack each and no alcohol to minors
# rbp-train experiment=cocktail_party (add bolt.reward_mode=shaping for the automaton's shaping)
defaults:
  - override /env: cocktail_party
  - override /fluents: cocktail_party
  - override /translator: games
  - override /bolt: cocktail_party
  - override /agent: mlp
algo:
  frames_per_batch: 2048
  total_frames: 1000000
logger:
  experiment_name: cocktail_party
