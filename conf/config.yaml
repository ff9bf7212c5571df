# rbp-train: PPO with restraining bolts. Override anything on the command line, e.g.
#   rbp-train experiment=open_box seed=1 algo.total_frames=200000
#   rbp-train experiment=open_box seed=1,2,3 bolt.reward_mode=terminal,shaping -m
defaults:
  - rbp_schema      # the typed schema (rbplatform.train.config.TrainConfig): unknown keys and bad types fail
  - _self_
  - env: babyai
  - translator: lambda
  - fluents: babyai
  - bolt: none
  - agent: babyai
  - algo: ppo
  - logger: mlflow
  - experiment: null
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

seed: 0
device: cpu
threads: 1          # torch threads per process (collection; why 1: docs/benchmarks.md)
update_threads: auto  # torch threads for advantages and minibatch updates; auto: the usable cores shared
                      # by parallel sweep jobs, at most 2
progress: true      # the tqdm bar (frames, fps, success, bolt satisfaction)
resume: null        # a checkpoint file or a run's output folder: continue it, in the same MLflow run

checkpoint:
  every: 5          # updates between checkpoints (MLflow receives metrics at each checkpoint)

eval:
  episodes: 100     # evaluation of the final policy (0 to skip)
  greedy: false     # sample from the policy (a memoryless agent acting greedily can loop forever);
                    # true takes argmax actions
  gif_episodes: 3   # episodes recorded in the evaluation GIF (0 for none)

hydra:
  job:
    chdir: false
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  callbacks:
    mlflow_sweep:
      _target_: rbplatform.train.sweeps.SweepParentCallback
      objective: null  # a metric, e.g. eval/bolt_satisfaction: what each sweep job returns to the sweeper
                       # (hydra/sweeper=optuna optimises it); null: eval/success_rate
