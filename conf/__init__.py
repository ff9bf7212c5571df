"""rbplatform's Hydra configs, read as ``pkg://rbplatform.conf``; the YAML files are package data."""
