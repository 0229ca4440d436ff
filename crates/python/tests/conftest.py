"""Shared set-up of the Python suite: the repository's fixtures and the command line.

The command line is `ROLLGRASP_CLI` when set, else the workspace's debug build
(`$CARGO_TARGET_DIR/debug/rollgrasp` or `target/debug/rollgrasp`), built with cargo when
absent, so that the comparisons with the command line always run.
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"


def _cli_path() -> Path:
    if os.environ.get("ROLLGRASP_CLI"):
        return Path(os.environ["ROLLGRASP_CLI"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    binary = target / "debug" / "rollgrasp"
    if not binary.exists():
        subprocess.run(
            ["cargo", "build", "--workspace", "--bin", "rollgrasp"], cwd=ROOT, check=True
        )
    return binary


class Cli:
    """Runs the command line and returns what it printed."""

    def __init__(self, binary: Path):
        self.binary = binary

    def run(self, *args, check=True):
        done = subprocess.run(
            [str(self.binary), *map(str, args)], cwd=ROOT, capture_output=True, text=True
        )
        if check and done.returncode != 0:
            raise AssertionError(f"rollgrasp {' '.join(map(str, args))} failed:\n{done.stderr}")
        return done

    def json(self, *args):
        return json.loads(self.run("--format", "json", *args).stdout)


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli(_cli_path())


@pytest.fixture(scope="session")
def figure6_dir(tmp_path_factory, cli) -> Path:
    """The paper's Figure 6 scene on a hand that also measures exact finger offsets (the
    fixture is the paper's hand, which measures none), and its measurements as the command
    line simulates them: data on which both the plain and the fused strategies run."""
    d = tmp_path_factory.mktemp("figure6")
    text = (FIXTURES / "figure6.ron").read_text()
    exact = "noise: (u: 0.0, theta: 0.0)"
    assert exact in text
    (d / "figure6.ron").write_text(text.replace(exact, "noise: (u: 0.0, theta: 0.0, offset: 0.0)"))
    cli.run("simulate", d / "figure6.ron", "--out", d / "sim")
    return d


@pytest.fixture(scope="session")
def figure6_scene_path(figure6_dir) -> Path:
    return figure6_dir / "figure6.ron"


@pytest.fixture(scope="session")
def figure6_measurements_path(figure6_dir) -> Path:
    return figure6_dir / "sim" / "measurements.ron"
