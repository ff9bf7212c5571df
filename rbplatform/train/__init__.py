"""Training: PPO on torchrl (``ppo``), the Hydra app ``rbp-train`` (``app``), MLflow (``tracking``),
checkpoints (``checkpoint``) and evaluation ``rbp-eval`` (``evaluate``)."""
