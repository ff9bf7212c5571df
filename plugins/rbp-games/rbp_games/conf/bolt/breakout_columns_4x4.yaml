# the papers' bolt on Breakout 4x4: the four columns left to right
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: breakout_columns_4x4
    sentence: "clear the 4 columns from left to right"
