# Tabular Sarsa(λ), the restraining-bolt papers' learner (rbplatform.train.sarsa): a Q-table over the
# discrete observations × automaton states, ε-greedy, eligibility traces. rbp-train algo=sarsa ...
defaults:
  - sarsa_schema   # the typed schema (rbplatform.train.config.SarsaConfig)
  - _self_

total_frames: 2000000
total_episodes: null       # stop after this many episodes as well (the papers' x axis)
frames_per_batch: 2048     # frames between logged metrics (a multiple of env.num_envs)
alpha: 0.1                 # step size
gamma: 0.999               # the papers' Breakout runs: γ 0.999, λ 0.99
trace_decay: 0.99          # λ
traces: replacing          # or accumulating
trace_length: 600          # visits kept per sub-environment ((γλ)^600 ≈ 0.001)
epsilon: 0.2               # ε-greedy, annealed linearly to epsilon_final over anneal_episodes
epsilon_final: 0.01
anneal_episodes: null      # null: over total_episodes (no annealing without it)
initial_q: 0.0
in_keys: null              # the observation keys making the state (null: every discrete one)
max_table: 50000000        # Q-table entries at most
