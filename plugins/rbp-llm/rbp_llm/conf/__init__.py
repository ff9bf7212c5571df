"""Hydra configs of rbp-llm (entry point ``rbplatform.configs: llm``): ``translator=llm``."""
