# the bolts of the three source experiments, observed but not rewarded (reward 0): how often the vanilla
# agent satisfies each of them by chance while it learns only the mission
reward_mode: on_accept
reward: 0.0
violation: 0.0
terminate_on_violation: false
shaping_base: terminal
count_possible: true
specs:
  - name: open_box
    sentence: go to a box and immediately open it
  - name: grey_ball_key_seq
    sentence: go to a grey ball and reach a grey key
    reading: 1
  - name: grey_ball_key_nonseq
    sentence: go to a grey ball and reach a grey key
    reading: 0
  - name: key_to_box
    sentence: pick up a key and keep it until you reach a box, then drop it
