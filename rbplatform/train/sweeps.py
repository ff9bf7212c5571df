"""The Hydra callback that groups a sweep's runs under one parent MLflow run.

Hydra builds its callbacks for every ``rbp-train`` start, so this module is light: MLflow is imported
only when a sweep (``-m``) starts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback


class SweepParentCallback(Callback):
    """Hydra callback: one parent MLflow run per ``-m`` sweep, so the dashboard groups the sweep's runs.

    Every job of the sweep tags its run ``rbp.sweep=<sweep dir>`` and nests under the parent
    (``mlflow.parentRunId``); with the joblib launcher the jobs find the parent by that tag.
    """

    def __init__(self, **_: Any):
        self._run: tuple[Any, str] | None = None

    def on_multirun_start(self, config: Any, **_: Any) -> None:
        from rbplatform.train.tracking import ROLE_TAG, SWEEP_TAG, Tracker, experiment_id, start_tags

        logger = config.logger
        client = Tracker.client_for(logger.tracking_uri)
        exp = experiment_id(client, logger.experiment_name)
        sweep = str(config.hydra.sweep.dir)
        tags = start_tags({SWEEP_TAG: sweep, ROLE_TAG: "sweep"})
        run = client.create_run(exp, run_name=f"sweep {Path(sweep).name}", tags=tags)
        self._run = (client, run.info.run_id)

    def on_multirun_end(self, config: Any, **_: Any) -> None:
        if self._run:
            client, run_id = self._run
            client.set_terminated(run_id, "FINISHED")
