"""rbp-example's Hydra configs (``env/corridor``, ``fluents/corridor``, ``experiment/corridor_back``).

rbplatform puts this package on ``rbp-train``'s config search path because ``pyproject.toml`` registers it
in the ``rbplatform.configs`` entry-point group; the YAML files are package data.
"""
