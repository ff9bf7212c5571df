# source experiment 1, from English: "go to a box and immediately open it"
# (the lambda translator reads it as F(at_box & X opened_box))
reward_mode: on_accept   # pay the bolt's reward on the transition that first satisfies it
reward: 1.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true     # also report satisfaction over the episodes whose level has the objects named
specs:
  - name: open_box
    sentence: go to a box and immediately open it
