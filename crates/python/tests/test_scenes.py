"""Scenes and data files between Python and the command line, their errors, `simulate` and
`run`."""

import math
from pathlib import Path

import numpy as np
import pytest

import rollgrasp


def cli_error(cli, *args):
    """What the command line says about a failure, without its `error: ` prefix."""
    done = cli.run(*args, check=False)
    assert done.returncode != 0
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), done.stderr
    return line[len("error: "):]


def test_a_scene_that_does_not_parse_names_the_line_as_the_cli_does(cli, tmp_path):
    text = 'Scene(name: "x", object: Disk(radius: 0.5))\n'
    path = tmp_path / "bad.ron"
    path.write_text(text)
    with pytest.raises(rollgrasp.SimError) as raised:
        rollgrasp.load_scene(path)
    assert raised.value.code == "parse"
    assert str(raised.value) == cli_error(cli, "simulate", path, "--out", tmp_path / "out")
    assert "missing field" in str(raised.value) and ":1:" in str(raised.value)
    with pytest.raises(rollgrasp.SimError, match=r"^here:1:"):
        rollgrasp.Scene.from_ron(text, origin="here")


def test_a_bad_value_names_the_field_as_the_cli_does(cli, tmp_path, figure6_scene_path):
    text = figure6_scene_path.read_text().replace("Disk(radius: 0.4), Disk", "Disk(radius: -0.4), Disk")
    path = tmp_path / "bad.ron"
    path.write_text(text)
    scene = rollgrasp.load_scene(path)  # parses: values are checked when used
    want = cli_error(cli, "simulate", path, "--out", tmp_path / "out")
    for call in (scene.check, lambda: rollgrasp.simulate(scene), lambda: rollgrasp.run(scene),
                 lambda: scene.finger):
        with pytest.raises(rollgrasp.SimError) as raised:
            call()
        assert raised.value.code == "invalid_shape"
        assert str(raised.value) == want
    assert "fingers.0" in want and "Disk radius must be a finite positive number" in want
    bad_interval = figure6_scene_path.read_text().replace("interval: 0.16666666666666666", "interval: -1.0")
    with pytest.raises(rollgrasp.SimError) as raised:
        rollgrasp.Scene.from_ron(bad_interval, origin="s.ron").check()
    assert raised.value.code == "invalid_scene" and "sensing.interval" in str(raised.value)


def test_a_missing_file_is_a_read_error_naming_it(tmp_path):
    with pytest.raises(rollgrasp.SimError) as raised:
        rollgrasp.load_scene(tmp_path / "none.ron")
    assert raised.value.code == "read" and "none.ron" in str(raised.value)
    with pytest.raises(rollgrasp.SimError) as raised:
        rollgrasp.load_measurements(tmp_path / "none.ron")
    assert raised.value.code == "read"


def test_a_scene_round_trips_through_the_command_line(cli, tmp_path, figure6_scene_path):
    scene = rollgrasp.load_scene(figure6_scene_path)
    assert scene.name == "figure6" and scene.initial == (2.44, 6.41)
    saved = tmp_path / "scene.ron"
    rollgrasp.save_scene(scene, saved)
    assert rollgrasp.load_scene(saved) == scene
    assert rollgrasp.Scene.from_ron(scene.to_ron()) == scene
    # The command line simulates the scene Python wrote, and Python reads what it wrote.
    cli.run("simulate", saved, "--out", tmp_path / "sim")
    from_cli = rollgrasp.load_measurements(tmp_path / "sim" / "measurements.ron")
    ours = rollgrasp.simulate(scene)
    np.testing.assert_array_equal(from_cli, ours["samples"])


def test_measurements_round_trip_through_the_command_line(cli, tmp_path, figure6_scene_path,
                                                         figure6_measurements_path):
    scene = rollgrasp.load_scene(figure6_scene_path)
    samples = rollgrasp.load_measurements(figure6_measurements_path)
    for name, data in (("with_offsets.ron", samples), ("plain.ron", samples[:, :5].copy())):
        path = tmp_path / name
        rollgrasp.save_measurements(path, data)
        np.testing.assert_array_equal(rollgrasp.load_measurements(path), data)
        want = cli.json("localize", figure6_scene_path, path)
        got = rollgrasp.localize(scene.object, scene.finger, scene.finger_bar, data)
        assert (got.s0, got.s0_bar, got.cost, got.strategy) == (
            want["s0"], want["s0_bar"], want["cost"], want["strategy"]["name"])
    # What the command line's simulate writes is, sample for sample, the text Python writes.
    cli.run("simulate", figure6_scene_path, "--out", tmp_path / "sim")
    written = (tmp_path / "sim" / "measurements.ron").read_text()
    rollgrasp.save_measurements(tmp_path / "again.ron", rollgrasp.simulate(scene)["samples"])
    assert (tmp_path / "again.ron").read_text() == written
    with pytest.raises(rollgrasp.InputError, match=r"\(n, 5\) or \(n, 7\)"):
        rollgrasp.save_measurements(tmp_path / "x.ron", np.zeros((3, 6)))
    assert not (tmp_path / "x.ron").exists()


def test_simulate_gives_the_measurements_and_the_truth_as_arrays(figure6_scene_path,
                                                                figure6_measurements_path):
    scene = rollgrasp.load_scene(figure6_scene_path)
    out = rollgrasp.simulate(scene)
    m, truth = out["measurements"], out["truth"]
    assert m["t"].shape == (19,) and m["offset"].shape == (19, 2)
    assert m["t"][-1] == pytest.approx(3.0, abs=1e-12)
    np.testing.assert_array_equal(
        out["samples"],
        np.column_stack([m["t"], m["u"], m["u_bar"], m["theta"], m["theta_bar"], m["offset"]]),
    )
    # The checked-in fixture, to rounding (the command line's own output is compared exactly
    # in the round-trip tests).
    np.testing.assert_allclose(
        out["samples"], rollgrasp.load_measurements(figure6_measurements_path), rtol=0, atol=1e-12
    )
    assert truth["perimeter"] == pytest.approx(scene.object.perimeter, rel=1e-15)
    assert (truth["s"][0], truth["s_bar"][0]) == (2.44, 6.41)
    # Exact sensors: the readings are the truth's, wrapped into the finger's perimeter.
    l_finger = 2 * math.pi * 0.4
    np.testing.assert_allclose(m["u"], np.mod(truth["u"], l_finger), atol=1e-12)
    assert out["warnings"] == []


def test_run_returns_the_reports_parts_with_its_keys_and_values(cli, tmp_path, figure6_scene_path):
    scene = rollgrasp.load_scene(figure6_scene_path)
    ours = rollgrasp.run(scene)
    report = cli.json("run", figure6_scene_path, "--out", tmp_path / "run")
    assert set(ours) == {"localization", "plan", "grasp", "perimeter", "scene"}
    assert ours["perimeter"] == report["perimeter"] and ours["scene"] == "figure6"
    for part in ("localization", "plan", "grasp"):
        missing = set(report[part]) - set(ours[part])
        # The solver's reports and the random guess of Figure 6 (c) stay in report.json.
        assert missing <= {"solver", "random_guess"}, (part, missing)
        for key, value in ours[part].items():
            assert value == report[part][key], (part, key)
    assert ours["grasp"]["holds"] is True
    assert ours["localization"]["error"] < 1e-6
    with pytest.raises(rollgrasp.InputError, match="strategy must be one of"):
        rollgrasp.run(scene, strategy="nope")


def test_run_takes_the_control_law_as_the_cli_does(cli, tmp_path, figure6_scene_path):
    scene = rollgrasp.load_scene(figure6_scene_path)
    ours = rollgrasp.run(scene, controller="open-loop")
    report = cli.json("run", figure6_scene_path, "--controller", "open-loop", "--out", tmp_path / "r")
    assert ours["grasp"]["law"] == "open-loop" == report["grasp"]["law"]
    assert ours["grasp"]["final"] == report["grasp"]["final"]
    assert rollgrasp.run(scene)["grasp"]["law"] == "feedback"
    with pytest.raises(rollgrasp.InputError, match='controller must be "feedback" or "open-loop"'):
        rollgrasp.run(scene, controller="pid")


BAD_INPUTS = Path(__file__).resolve().parents[2] / "cli" / "tests" / "bad_inputs"


def test_a_motion_that_fails_is_a_kinematics_error_as_the_cli_says(cli, tmp_path):
    path = BAD_INPUTS / "contact_lost.ron"
    scene = rollgrasp.load_scene(path)
    want = cli_error(cli, "simulate", path, "--out", tmp_path / "out")
    with pytest.raises(rollgrasp.KinematicsError) as raised:
        rollgrasp.simulate(scene)
    assert str(raised.value) == want
    assert "loses contact" in want
    # Code written against the coarser classes keeps catching it.
    assert isinstance(raised.value, rollgrasp.SimError)
    assert isinstance(raised.value, rollgrasp.RollgraspError)
    with pytest.raises(rollgrasp.KinematicsError) as raised:
        rollgrasp.run(scene)
    assert isinstance(raised.value, rollgrasp.ProcedureError)
    assert raised.value.code == "sensing"


def test_a_plan_that_cannot_be_carried_out_is_a_control_error_as_the_cli_says(cli, tmp_path):
    path = BAD_INPUTS / "tiny_omega_max.ron"
    want = cli_error(cli, "run", path, "--out", tmp_path / "out")
    with pytest.raises(rollgrasp.ControlError) as raised:
        rollgrasp.run(rollgrasp.load_scene(path))
    assert str(raised.value) == want
    assert isinstance(raised.value, rollgrasp.ProcedureError)
    assert not isinstance(raised.value, rollgrasp.KinematicsError)
