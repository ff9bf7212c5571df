"""rbp-learn's Hydra configs (the ``rbplatform.configs`` entry point): the learned-bolt experiment."""
