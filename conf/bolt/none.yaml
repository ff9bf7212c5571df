# no restraining bolt: the vanilla agent
reward_mode: terminal
reward: 1.0
specs: []
