# RLgames' Sapientino bolt with three visits per colour (every token of the map)
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: sapientino_thrice
    sentence: "bip three times on each of red, green, blue, pink, brown, gray and purple in this order, and nowhere else, never twice on the same cell"
