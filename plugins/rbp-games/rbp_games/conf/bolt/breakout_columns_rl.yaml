# Breakout 3x3: the columns right to left
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: breakout_columns_rl
    sentence: "clear the 3 columns from right to left"
