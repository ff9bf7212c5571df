"""One writer of the load test: an MLflow run written through rbplatform's ``Tracker`` as training writes
it — params, per-batch metrics flushed every ``checkpoint.every`` batches, the artifacts of a run.

    python writer.py URI EXPERIMENT INDEX BATCHES FOLDER

It makes its run, touches ``FOLDER/ready-INDEX``, waits for ``FOLDER/go`` (so that all writers write at
once), then writes and prints a JSON line: the run id, when its writes began and ended, its retries.
"""

from __future__ import annotations

import io
import json
import sys
import time
from pathlib import Path

FRAMES_PER_BATCH = 512
FLUSH_EVERY = 5
KEYS = [
    "train/fps",
    "train/episodes",
    "train/episode_return",
    "train/episode_length",
    "train/success_rate",
    "train/bolt_satisfaction",
    "train/bolt_back_satisfaction",
    "train/bolt_reward",
    "train/loss_objective",
    "train/loss_critic",
    "train/loss_entropy",
    "train/entropy",
    "train/kl_approx",
    "train/clip_fraction",
    "train/explained_variance",
    "train/grad_norm",
    "train/lr",
    "train/entropy_coeff",
]
# what a run logs besides metrics, with the artifact path each ends up at
ARTIFACTS = [
    "config.yaml",
    "bolts/back/translation.json",
    "bolts/back/rule0_dfa.svg",
    "learning_curve.png",
    "eval.gif",
    "checkpoints/last.pt",
]


def _images(folder: Path, index: int) -> list[tuple[Path, str | None]]:
    from PIL import Image

    png = folder / f"curve-{index}" / "learning_curve.png"
    gif = folder / f"eval-{index}" / "eval.gif"
    for path in (png, gif):
        path.parent.mkdir(exist_ok=True)
    Image.new("RGB", (320, 120), (index * 20, 90, 160)).save(png)
    frames = [Image.new("P", (64, 64), colour) for colour in range(8)]
    frames[0].save(gif, save_all=True, append_images=frames[1:], duration=100)
    checkpoint = folder / f"ckpt-{index}" / "last.pt"
    checkpoint.parent.mkdir(exist_ok=True)
    checkpoint.write_bytes(bytes(range(256)) * 800)  # 200 KiB
    return [(png, None), (gif, None), (checkpoint, "checkpoints")]


def main(uri: str, experiment: str, index: int, batches: int, folder: Path) -> None:
    from rbplatform.train.tracking import Tracker

    tracker = Tracker(uri, experiment, run_name=f"writer-{index}", tags={"rbp.env": "load-test"})
    files = _images(folder, index)
    (folder / f"ready-{index}").touch()
    deadline = time.monotonic() + 300
    while not (folder / "go").exists():
        if time.monotonic() > deadline:
            sys.exit("writer: no go within 300 s")
        time.sleep(0.01)
    began = time.time()
    tracker.log_params([(f"param.{i}", i * index) for i in range(120)])
    tracker.log_text(f"seed: {index}\n", "config.yaml")
    record = {"name": "back", "rules": [{"formula": "F(at_blue & X at_green)", "reward": 1.0}]}
    tracker.log_dict(record, "bolts/back/translation.json")
    tracker.log_text("<svg xmlns='http://www.w3.org/2000/svg'/>", "bolts/back/rule0_dfa.svg")
    for batch in range(1, batches + 1):
        values = {key: index + batch / (j + 1) for j, key in enumerate(KEYS)}
        tracker.log_metrics(values, FRAMES_PER_BATCH * batch)
        if batch % FLUSH_EVERY == 0:
            tracker.flush()
    tracker.flush()
    for path, where in files:
        tracker.log_artifact(path, where)
    tracker.end("FINISHED")
    ended = time.time()
    print(json.dumps({"run_id": tracker.run_id, "began": began, "ended": ended, "retries": tracker.retries}))


if __name__ == "__main__":
    sys.stdout = io.TextIOWrapper(sys.stdout.buffer, line_buffering=True)
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), Path(sys.argv[5]))
