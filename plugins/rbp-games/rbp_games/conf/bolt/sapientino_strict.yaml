# rltg-examples' strict Sapientino bolt: bip the 7 colours in order and nowhere else
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: sapientino_strict
    formula: "<(!bip)*; red & bip; (!bip)*; green & bip; (!bip)*; blue & bip; (!bip)*; pink & bip; (!bip)*; brown & bip; (!bip)*; gray & bip; (!bip)*; purple & bip>true"
