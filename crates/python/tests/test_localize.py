"""Localization from Python: Figure 6 to the same digits as the command line, every strategy,
and arrays of the wrong shape, dtype or values refused with a message that says what is
allowed."""

import re
from pathlib import Path

import numpy as np
import pytest

import rollgrasp

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def figure6(figure6_scene_path, figure6_measurements_path):
    scene = rollgrasp.load_scene(figure6_scene_path)
    samples = rollgrasp.load_measurements(figure6_measurements_path)
    return scene, samples


def localize(figure6, samples=None, **kwargs):
    scene, all_samples = figure6
    return rollgrasp.localize(
        scene.object,
        scene.finger,
        scene.finger_bar,
        all_samples if samples is None else samples,
        **kwargs,
    )


def test_the_readmes_example_runs_and_finds_figure_6(capsys, monkeypatch):
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {})
    s0, s0_bar = map(float, capsys.readouterr().out.split())
    assert s0 == pytest.approx(2.44, abs=1e-12)
    assert s0_bar == pytest.approx(6.41, abs=1e-12)


@pytest.mark.parametrize(
    "flags, kwargs",
    [
        ([], {}),
        (["--strategy", "global"], {"strategy": "global"}),
        (["--strategy", "multi", "--starts", "7", "--seed", "3"], {"strategy": "multi", "starts": 7, "seed": 3}),
        (["--strategy", "single", "--guess", "2.3,6.5"], {"strategy": "single", "guess": (2.3, 6.5)}),
        (["--strategy", "global", "--noise-u", "0.001", "--noise-theta", "0.002"],
         {"strategy": "global", "noise_u": 0.001, "noise_theta": 0.002}),
    ],
)
def test_figure6_gives_the_command_lines_digits(
    cli, figure6, figure6_scene_path, figure6_measurements_path, flags, kwargs
):
    want = cli.json("localize", figure6_scene_path, figure6_measurements_path, *flags)
    got = localize(figure6, **kwargs)
    assert got.strategy == want["strategy"]["name"]
    # The same digits: JSON writes the shortest text that reads back as the same float.
    assert repr(got.s0) == repr(want["s0"])
    assert repr(got.s0_bar) == repr(want["s0_bar"])
    assert got.cost == want["cost"]
    assert got.perimeter == want["perimeter"]
    assert got.equivalent == want["equivalent"]
    std = want["std"]
    assert got.std == (None if std is None else (std["s0"], std["s0_bar"]))
    assert got.solutions == [(p["s0"], p["s0_bar"], p["cost"]) for p in want["solutions"]]
    assert got.warnings == want["warnings"]


def test_the_default_strategy_follows_the_offsets(figure6):
    _, samples = figure6
    assert samples.shape == (19, 7)
    assert localize(figure6).strategy == "fused"
    found = localize(figure6, samples[:, :5].copy())
    assert found.strategy == "global" and found.certified and found.grid_size > 0
    cert = found.certificate
    assert cert["complete"] and cert["optimal"] and cert["cells"] > 0
    assert cert["best_cost"] <= found.cost * (1 + 1e-9) + 1e-20
    assert cert["threshold"] >= cert["best_cost"]
    assert cert["lower_bound"] is None or cert["lower_bound"] > cert["threshold"]
    assert found.s0 == pytest.approx(2.44, abs=1e-9)
    assert found.s0_bar == pytest.approx(6.41, abs=1e-9)
    assert found.equivalents == found.solutions[: found.equivalent]
    single = localize(figure6, strategy="single", guess=(2.3, 6.5))
    assert not single.certified and single.grid_size is None and single.certificate is None


def test_samples_of_the_wrong_shape_are_refused(figure6):
    _, samples = figure6
    with pytest.raises(rollgrasp.InputError) as raised:
        localize(figure6, samples[:, :4].copy())
    message = str(raised.value)
    assert "(n, 5) or (n, 7)" in message and "got shape (19, 4)" in message, message
    assert isinstance(raised.value, ValueError)
    assert raised.value.code == "invalid_input"
    with pytest.raises(rollgrasp.InputError, match=r"got shape \(95,\)"):
        localize(figure6, samples[:, :5].ravel())
    with pytest.raises(rollgrasp.InputError, match=r"got shape \(19, 7, 1\)"):
        localize(figure6, samples[:, :, None])


def test_samples_of_the_wrong_dtype_are_refused(figure6):
    _, samples = figure6
    with pytest.raises(rollgrasp.InputError, match=r"samples must be a float64 array, got dtype float32"):
        localize(figure6, samples.astype(np.float32))
    with pytest.raises(rollgrasp.InputError, match="float64.*int64"):
        localize(figure6, np.zeros((5, 5), dtype=np.int64))
    with pytest.raises(rollgrasp.InputError, match="sequence of numbers, got str"):
        localize(figure6, "samples.ron")


def test_values_that_are_not_finite_are_named_by_row_and_column(figure6):
    _, samples = figure6
    bad = samples.copy()
    bad[3, 1] = np.nan
    with pytest.raises(rollgrasp.InputError, match=r"samples\[3, 1\] \(u\) is not finite: NaN"):
        localize(figure6, bad)
    bad = samples.copy()
    bad[4, 6] = np.inf
    with pytest.raises(rollgrasp.InputError, match=r"samples\[4, 6\] \(offset_y\) is not finite: inf"):
        localize(figure6, bad)


def test_a_sample_without_an_offset_has_nan_in_both_columns(figure6):
    _, samples = figure6
    partial = samples.copy()
    partial[2, 5:] = np.nan
    # Not every sample has an offset, so the default is the global search without them.
    found = localize(figure6, partial)
    assert found.strategy == "global"
    with pytest.raises(rollgrasp.LocalizationError) as raised:
        localize(figure6, partial, strategy="fused")
    assert raised.value.code
    assert "2" in str(raised.value)


def test_lists_are_read_as_float64_arrays(figure6):
    _, samples = figure6
    from_list = localize(figure6, samples[:, :5].tolist())
    from_array = localize(figure6, samples[:, :5].copy())
    assert (from_list.s0, from_list.s0_bar) == (from_array.s0, from_array.s0_bar)


def test_the_librarys_refusals_are_localization_errors(figure6):
    scene, samples = figure6
    with pytest.raises(rollgrasp.LocalizationError) as raised:
        localize(figure6, samples[:2])
    assert raised.value.code and str(raised.value)
    backwards = samples.copy()
    backwards[5, 0] = backwards[4, 0]
    with pytest.raises(rollgrasp.LocalizationError, match="5"):
        localize(figure6, backwards)
    disk = rollgrasp.Disk(1.0)
    with pytest.raises(rollgrasp.LocalizationError):
        rollgrasp.localize(disk, scene.finger, scene.finger_bar, samples)
    with pytest.raises(rollgrasp.InputError, match="strategy must be one of single, multi, global, fused"):
        localize(figure6, strategy="grid")
    with pytest.raises(rollgrasp.InputError, match="noise_u must be a finite number >= 0"):
        localize(figure6, noise_u=-1.0)


def test_the_online_localizer_becomes_certain_on_figure6(figure6):
    scene, samples = figure6
    online = rollgrasp.OnlineLocalizer(scene.object, scene.finger, scene.finger_bar, tolerance=0.01)
    updates = [online.update(row) for row in samples]
    assert [u.samples for u in updates] == list(range(1, 20))
    assert updates[0].s0 is None and updates[1].s0 is None
    last = updates[-1]
    assert last.certain and last.fused and last.alternatives == 1
    assert last.s0 == pytest.approx(2.44, abs=1e-9)
    assert last.s0_bar == pytest.approx(6.41, abs=1e-9)
    np.testing.assert_array_equal(online.samples, samples)
    # A refused sample is not kept, and the stream goes on.
    with pytest.raises(rollgrasp.LocalizationError):
        online.update(samples[0])
    with pytest.raises(rollgrasp.InputError, match="5 or 7 numbers"):
        online.update(samples[0, :4])
    assert online.samples.shape == (19, 7)
    with pytest.raises(rollgrasp.LocalizationError):
        rollgrasp.OnlineLocalizer(scene.object, scene.finger, scene.finger_bar, strategy="multi")


def test_a_long_localization_lets_other_threads_run(figure6):
    """The search runs without the GIL: while it runs, a Python thread keeps running. Were the
    GIL held, the loop below would stall for the whole call."""
    import threading
    import time

    result = {}

    def work():
        start = time.perf_counter()
        result["found"] = localize(figure6, strategy="multi", starts=600)
        result["seconds"] = time.perf_counter() - start

    worker = threading.Thread(target=work)
    ticks = [time.perf_counter()]
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    longest_stall = max(b - a for a, b in zip(ticks, ticks[1:]))
    assert result["found"].s0 == pytest.approx(2.44, abs=1e-9)
    assert longest_stall < 0.5 * result["seconds"], (longest_stall, result["seconds"])
