"""rbp-example: the smallest complete rbplatform plugin, meant to be copied."""
