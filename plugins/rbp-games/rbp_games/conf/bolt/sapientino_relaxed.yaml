# rltg-examples' relaxed Sapientino bolt: bip the 7 colours in order, anything in between
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true
specs:
  - name: sapientino_relaxed
    formula: "<true*; red & bip; true*; green & bip; true*; blue & bip; true*; pink & bip; true*; brown & bip; true*; gray & bip; true*; purple & bip>true"
