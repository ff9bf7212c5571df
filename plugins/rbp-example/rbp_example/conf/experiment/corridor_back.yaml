# @package _global_
# rbp-example's preset: PPO on the corridor with one bolt, "step back from blue to green once", in about a
# minute on a laptop: rbp-train experiment=corridor_back
defaults:
  - override /env: corridor
  - override /fluents: corridor
  - override /agent: mlp
bolt:
  specs:
    - name: back
      formula: "F(at_blue & X at_green)"
algo:
  frames_per_batch: 512
  minibatch_size: 128
  total_frames: 6144
logger:
  experiment_name: corridor_back
