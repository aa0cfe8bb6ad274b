"""Fixtures of the module's tests: the command line (GROUNDCAL_CLI) and the source tree
(GROUNDCAL_SOURCE_DIR), which CTest's python_module test sets (python/CMakeLists.txt)."""

import json
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("GROUNDCAL_SOURCE_DIR",
                                     pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture(scope="session")
def source():
    return SOURCE


@pytest.fixture(scope="session")
def cli():
    """The groundcal command line, run with arguments; returns the CompletedProcess."""
    path = os.environ.get("GROUNDCAL_CLI")
    if not path or not os.access(path, os.X_OK):
        pytest.skip("GROUNDCAL_CLI is not set to the groundcal executable")

    def run(*args, check=True):
        done = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"groundcal {' '.join(map(str, args))}: exit "
                                 f"{done.returncode}\n{done.stderr}")
        return done

    return run


@pytest.fixture(scope="session")
def rendered_road(tmp_path_factory, cli):
    """datasets/scenarios/render_road.json rendered as PNG (lossless, so that Python's decoder
    and OpenCV's give the same pixels): its folder, with dataset.json (the truth) and
    camera.json."""
    scenario = json.loads((SOURCE / "datasets/scenarios/render_road.json").read_text())
    scenario["appearance"]["format"] = "png"
    scenario["drive"]["frames"] = 6
    work = tmp_path_factory.mktemp("road")
    (work / "scenario.json").write_text(json.dumps(scenario))
    cli("render", "--scenario", work / "scenario.json", "--out", work / "images")
    return work / "images"
