# PPO (torchrl ClipPPOLoss + GAE)
defaults:
  - ppo_schema   # the typed schema (rbplatform.train.config.PPOConfig)
  - _self_

total_frames: 200000
frames_per_batch: 2048     # = env.num_envs x steps per env
minibatch_size: 256
epochs: 4
lr: 0.001
adam_eps: 1.0e-08
gamma: 0.99
gae_lambda: 0.95
clip_epsilon: 0.2
entropy_coeff: 0.01
# linear annealing over the first anneal_frames frames (null: algo.total_frames) to these values (null: constant)
lr_final: null
entropy_coeff_final: null
anneal_frames: null
critic_coeff: 0.5
# counterfactual automaton experience: a critic loss on K other automaton states per frame, weight c (0: off;
# rbplatform/train/counterfactual.py)
counterfactual_coeff: 0.0
counterfactual_states: 2
loss_critic_type: l2
normalize_advantage: true
max_grad_norm: 0.5
recurrence: 16             # agents with memory: minibatches of chunks of this many consecutive frames
collector_workers: 1       # >1: MultiSyncCollector with that many env processes
collector: local           # local: in this process (or collector_workers MultiSyncCollector processes);
                           # distributed, ray: collector_workers torchrl distributed workers (docs/scaling.md)
