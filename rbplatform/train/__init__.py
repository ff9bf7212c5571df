"""Training: the typed config (``config``) and where it comes from (``configs``), the run's pieces
(``setup``), PPO on torchrl (``ppo``), the Hydra app ``rbp-train`` (``app``), MLflow (``tracking``,
``artifacts``), checkpoints (``checkpoint``), episode statistics (``stats``), and the policy evaluation of
``rbp-eval`` (``policy_eval``, ``recording``, ``eval_app``); ``compare`` draws groups of runs."""
