# source experiment 1 as two bolts: ◇at_box and □(at_box → ○opened_box)
reward_mode: terminal    # a safety rule (□) is satisfied at every step; pay at the episode's end
reward: 1.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true
specs:
  - name: reach_box
    formula: F at_box
  - name: open_next
    formula: G(at_box -> X opened_box)
