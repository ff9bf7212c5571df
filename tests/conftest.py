"""Shared test set-up: one torch thread per process (two threads on two cores is far slower)."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import torch

torch.set_num_threads(1)
