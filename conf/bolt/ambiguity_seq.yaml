# source experiment 2, the sequential reading of an ambiguous sentence:
# "go to a grey ball and reach a grey key" -> F(at_grey_ball & F at_grey_key)
# (the lambda translator's second reading; its first is the non-sequential one)
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true
specs:
  - name: grey_ball_key
    sentence: go to a grey ball and reach a grey key
    reading: 1
