"""A real BabyAI run on the tracking server, then the dashboard as a person sees it, in headless Chromium.

Screenshots go to ``test-artifacts/dashboard/`` at the checkout's root (or ``$RBP_SCREENSHOTS``).
Skipped, with the reason, without Debian's chromium and chromium-driver (`make test` installs them).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mlflow.tracking import MlflowClient

from rbplatform.server.mlflow_server import dashboard_url
from rbplatform.train.tracking import DESCRIPTION_TAG, EXPERIMENT_KIND, EXPERIMENT_KIND_TAG

from .conftest import ENV, RBP_TRAIN
from .test_server import artifact_paths, steps

CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
ROOT = Path(__file__).resolve().parents[2]
SHOTS = Path(os.environ.get("RBP_SCREENSHOTS") or ROOT / "test-artifacts" / "dashboard")
SENTENCE = "go to a box and immediately open it"
FORMULA = "F(at_box & X opened_box)"
BATCHES = 4

pytestmark = pytest.mark.skipif(
    not (CHROMIUM and CHROMEDRIVER),
    reason="Debian's chromium and chromium-driver are not installed (make system installs them)",
)


@pytest.fixture(scope="module")
def babyai_run(tracking_server, tmp_path_factory) -> dict[str, Any]:
    """``experiment=open_box`` (the bolt from English, the evaluation GIF) for four batches, on the server."""
    folder = tmp_path_factory.mktemp("babyai")
    experiment = f"dashboard-{os.getpid()}"
    done = subprocess.run(
        [
            RBP_TRAIN,
            "experiment=open_box",
            "progress=false",
            f"logger.tracking_uri={tracking_server.url}",
            f"logger.experiment_name={experiment}",
            f"hydra.run.dir={folder / 'run'}",
            f"algo.total_frames={BATCHES * 512}",
            "algo.frames_per_batch=512",
            "env.num_envs=4",
            "eval.episodes=2",
            "eval.gif_episodes=1",
        ],
        cwd=folder,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    client = MlflowClient(tracking_server.url)
    exp = client.get_experiment_by_name(experiment)
    (run,) = client.search_runs([exp.experiment_id])
    return {"client": client, "experiment": exp, "run": run, "url": tracking_server.url}


def test_a_babyai_run_arrives_whole_on_the_server(babyai_run):
    client, run, exp = babyai_run["client"], babyai_run["run"], babyai_run["experiment"]
    assert exp.tags[EXPERIMENT_KIND_TAG] == EXPERIMENT_KIND
    assert run.info.status == "FINISHED"
    assert steps(client, run.info.run_id, "train/fps") == [512 * (b + 1) for b in range(BATCHES)]
    assert {
        "config.yaml",
        "bolts/open_box/translation.json",
        "bolts/open_box/rule0_dfa.svg",
        "bolts/open_box/rule0_dfa.dot",
        "learning_curve.png",
        "eval.gif",
        "checkpoints/last.pt",
    } <= artifact_paths(client, run.info.run_id)
    description = run.data.tags[DESCRIPTION_TAG]
    assert f"“{SENTENCE}” → `{FORMULA}`" in description, description


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """Headless Chromium driven through chromedriver, a fresh profile, nothing downloaded."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="rbp-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--window-size=1500,1000",
    ):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _wait(driver: Any, condition: Any, what: str, timeout: float = 60) -> Any:
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, timeout, poll_frequency=0.2).until(condition, message=f"no {what}")


def _text_shown(*texts: str):
    from selenium.webdriver.common.by import By

    def shown(driver: Any) -> bool:
        body = driver.find_element(By.TAG_NAME, "body").text
        return all(text in body for text in texts)

    return shown


def _click_text(driver: Any, text: str) -> None:
    from selenium.webdriver.common.by import By

    locator = (By.XPATH, f"//*[normalize-space(text())='{text}']")

    def visible(d: Any) -> list[Any]:
        return [element for element in d.find_elements(*locator) if element.is_displayed()]

    _wait(driver, visible, f"{text!r} to click")[0].click()


def _close_assistant(driver: Any) -> None:
    """MLflow 3.18 opens its Assistant beside every page; close it so that the page is seen whole."""
    from selenium.webdriver.common.by import By

    for button in driver.find_elements(By.XPATH, "//button[@aria-label='Close']"):
        if button.is_displayed():
            button.click()


def _shot(driver: Any, name: str) -> Path:
    SHOTS.mkdir(parents=True, exist_ok=True)
    path = SHOTS / f"{name}.png"
    assert driver.save_screenshot(str(path)), path
    return path


def _previewed_image(driver: Any) -> Any:
    """The artifact preview's image, once the browser has decoded it (its natural width is known)."""
    from selenium.webdriver.common.by import By

    def loaded(d: Any) -> Any:
        for img in d.find_elements(By.XPATH, "//img[starts-with(@src, 'blob:')]"):
            if d.execute_script("return arguments[0].complete && arguments[0].naturalWidth", img):
                return img
        return False

    return _wait(driver, loaded, "previewed image")


def test_the_experiment_opens_in_the_model_training_view(babyai_run, browser):
    exp, run = babyai_run["experiment"], babyai_run["run"]
    browser.get(dashboard_url(babyai_run["url"], exp.experiment_id))
    _wait(browser, _text_shown(exp.name, run.info.run_name, "Model registry"), "runs table")
    _close_assistant(browser)
    _shot(browser, "experiment_runs")


def test_a_plain_link_reaches_the_runs_with_the_model_training_toggle(babyai_run, browser):
    """MLflow's own links (``rbp-train`` prints one) carry no view: one click on the toggle shows the runs."""
    exp, run = babyai_run["experiment"], babyai_run["run"]
    browser.get(f"{babyai_run['url']}/#/experiments/{exp.experiment_id}")
    _click_text(browser, "Model training")
    _wait(browser, _text_shown(run.info.run_name, "Model registry"), "runs table")


def test_the_run_page_shows_the_bolt_and_its_metrics(babyai_run, browser):
    from selenium.webdriver.common.by import By

    exp, run = babyai_run["experiment"], babyai_run["run"]
    browser.get(dashboard_url(babyai_run["url"], exp.experiment_id, run.info.run_id))
    _wait(browser, _text_shown("Description", SENTENCE, FORMULA), "bolt in the description")
    _close_assistant(browser)
    _shot(browser, "run_overview")
    _click_text(browser, "Model metrics")
    search = (By.XPATH, "//input[contains(@placeholder, 'Search metric')]")
    _wait(browser, lambda d: d.find_elements(*search), "chart search")[0].send_keys("train/bolt")
    _wait(browser, _text_shown("bolt_satisfaction", "bolt_open_box_satisfaction", "bolt_reward"), "charts")
    plots = _wait(browser, lambda d: d.find_elements(By.CSS_SELECTOR, ".js-plotly-plot"), "drawn charts")
    assert len(plots) >= 3  # the bolt's satisfaction, all bolts' satisfaction, the bolt reward
    _shot(browser, "run_metrics")


@pytest.mark.parametrize(
    ("path", "name"),
    [
        (["bolts", "open_box", "rule0_dfa.svg"], "artifact_dfa_svg"),
        (["learning_curve.png"], "artifact_learning_curve"),
        (["eval.gif"], "artifact_eval_gif"),
    ],
)
def test_the_artifacts_preview(babyai_run, browser, path, name):
    exp, run = babyai_run["experiment"], babyai_run["run"]
    browser.get(dashboard_url(babyai_run["url"], exp.experiment_id, run.info.run_id, tab="artifacts"))
    _wait(browser, _text_shown("learning_curve.png", "eval.gif", "bolts"), "artifact tree")
    _close_assistant(browser)
    for part in path:
        _click_text(browser, part)
    _wait(browser, _text_shown("/".join(path)), "the preview's title")
    image = _previewed_image(browser)
    assert browser.execute_script("return arguments[0].naturalWidth", image) > 100
    _shot(browser, name)
