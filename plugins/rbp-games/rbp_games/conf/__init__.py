"""rbp-games' Hydra configs: ``env/``, ``fluents/``, ``translator/``, ``bolt/`` and ``experiment/`` presets.

Registered in the ``rbplatform.configs`` entry-point group, so ``rbp-train experiment=breakout_columns``
finds them with no flag; the YAML files are package data.
"""
