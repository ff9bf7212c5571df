# @package _global_
# The experiment of De Giacomo et al., ICAPS 2020, on BabyAI (docs/learned-bolts.md): a bolt learned from an
# expert's fluent traces (the full-state planner of rbp_learn.babyai_expert, by rbp learn-bolt) installed on
# PPO with its egocentric view. The plugin ships the DFA these two commands learned (rbp_learn/data, its
# provenance inside); to learn your own, run them and pass it with bolt.specs.0.dfa=learned_open_box.json:
#   python -m rbp_learn.babyai_expert --episodes 300 --out expert.jsonl
#   rbp learn-bolt expert.jsonl --atoms at_box,opened_box --goal-at-end \
#     --domain 'G(!(at_box & opened_box) & (!at_box -> WX !opened_box))' --out learned_open_box.json
#   rbp-train experiment=learned_open_box seed=0
# The comparison's other two learners: the true bolt,
#   rbp-train experiment=learned_open_box 'bolt.specs=[{name: open_box, formula: "F(at_box & X opened_box)"}]'
# and no bolt (the true bolt observed, paying nothing): the same with bolt.reward=0.
# The learner is the MiniGrid baselines' CNN on the 7x7 view (agent=minigrid, ~10x cheaper than FiLM; the
# mission is always "go to the red ball"), 100 K frames: 2-7 minutes a run on 2 shared cores.
defaults:
  - override /env: babyai
  - override /agent: minigrid
bolt:
  specs:
    - name: open_box
      dfa: pkg://rbp_learn/data/learned_open_box.json
env:
  id: BabyAI-GoToRedBall-v0
algo:
  total_frames: 100000
logger:
  experiment_name: learned_open_box
