# sapientino_relaxed in English
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true
specs:
  - name: sapientino_relaxed_en
    sentence: "bip on red, green, blue, pink, brown, gray and purple in this order"
