"""A real MLflow tracking server for rbplatform: PostgreSQL as the backend store, a local artifact root.

    python -m rbplatform.server run      # `make server`: both in the foreground until Ctrl-C
    python -m rbplatform.server start    # in the background; then `stop`, `status`
    rbp-train experiment=corridor_back logger.tracking_uri=http://127.0.0.1:5000

``postgres`` runs the cluster, ``mlflow_server`` the MLflow server, ``stack`` the two together
(:class:`TrackingServer`). It needs Debian's ``postgresql`` and ``psycopg2`` (``rbplatform[server]``).
"""

from rbplatform.server.postgres import ServerError
from rbplatform.server.stack import TrackingServer

__all__ = ["ServerError", "TrackingServer"]
