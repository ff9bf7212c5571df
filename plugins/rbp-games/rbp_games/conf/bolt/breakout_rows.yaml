# Breakout 3x3: the rows bottom-up
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: breakout_rows
    sentence: "clear the 3 rows from bottom to top"
