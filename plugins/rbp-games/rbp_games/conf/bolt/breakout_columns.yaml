# the papers' bolt on Breakout 3x3: remove the columns left to right (their LDLf formula, l_i = col_i, tt = true); a column out of order ends the episode, as in RLgames
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: breakout_columns
    formula: "<(!col_0&!col_1&!col_2)*;(col_0&!col_1&!col_2);(col_0&!col_1&!col_2)*;(col_0&col_1&!col_2);(col_0&col_1&!col_2)*;(col_0&col_1&col_2)>true"
