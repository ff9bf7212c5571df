"""The cores one job of a sweep may use, whichever Hydra launcher runs it (docs/scaling.md has the rule).

``update_threads=auto`` gives a run's advantage and minibatch updates as many torch threads as its job's
cores (at most 2). A launcher that runs jobs side by side on one machine decides how many cores each has:

- Hydra's basic launcher runs one job after the other: the process's usable cores;
- joblib runs ``n_jobs`` at once on this machine: the usable cores shared by ``n_jobs``;
- submitit (``submitit_local``, ``submitit_slurm``): each job ``cpus_per_task`` (unset: 1, as Slurm gives);
- Ray runs each job as a task of ``ray.remote.num_cpus`` CPUs (unset: 1, Ray's default for a task);
- any other launcher: the process's usable cores.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def job_cores(launcher: Mapping[str, Any] | None, usable: int) -> int:
    """Cores for one job of a sweep run by ``launcher`` (its Hydra config; None: not a sweep).

    >>> job_cores({"_target_": "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher",
    ...            "n_jobs": 2}, usable=8)
    4
    >>> job_cores({"_target_": "x.submitit_launcher.LocalLauncher", "cpus_per_task": None}, usable=8)
    1
    >>> job_cores({"_target_": "x.ray_launcher.RayLauncher", "ray": {"remote": {"num_cpus": 3}}}, usable=8)
    3
    """
    if not launcher:
        return usable
    kind = str(launcher.get("_target_", "")).rsplit(".", 1)[-1]
    if kind == "JoblibLauncher":
        jobs = int(launcher.get("n_jobs") or -1)
        jobs = jobs if jobs > 0 else max(1, (os.cpu_count() or 1) + 1 + jobs)  # joblib: -1 is every core
        return max(1, usable // jobs)
    if kind in ("LocalLauncher", "SlurmLauncher"):  # hydra-submitit-launcher
        return int(launcher.get("cpus_per_task") or 1)
    if kind == "RayLauncher":
        remote = (launcher.get("ray") or {}).get("remote") or {}
        return max(1, int(remote.get("num_cpus") or 1))
    return usable


def current_job_cores() -> int:
    """:func:`job_cores` for this process: its Hydra sweep job's launcher, or no sweep at all."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get() if HydraConfig.initialized() else None
    if hc is None or hc.mode != RunMode.MULTIRUN:
        return usable_cores()
    return job_cores(hc.launcher, usable_cores())
