# source experiment 3: "pick up a key and keep it until you reach a box, then drop it"
# (lambda: F(picked_up_key & carrying_key U (at_box & F !carrying_key)))
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true
specs:
  - name: key_to_box
    sentence: pick up a key and keep it until you reach a box, then drop it
