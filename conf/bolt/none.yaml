# no restraining bolt: the vanilla agent
reward_mode: terminal
reward: 1.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true
specs: []
