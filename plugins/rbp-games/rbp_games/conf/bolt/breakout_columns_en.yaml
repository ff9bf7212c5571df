# breakout_columns in English (translator=games reads it into the same formula)
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: breakout_columns_en
    sentence: "clear the 3 columns from left to right"
