# RLgames' Sapientino bolt with two visits per colour: each colour bipped twice in order, on distinct cells, no other bip
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: sapientino_twice
    sentence: "bip twice on each of red, green, blue, pink, brown, gray and purple in this order, and nowhere else, never twice on the same cell"
