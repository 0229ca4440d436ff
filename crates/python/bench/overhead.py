"""The Python overhead of one `rollgrasp.localize` call on the paper's Figure 6.

Times the call from Python (argument checks, the samples array read into the library's
samples, the shapes copied into a hand, the result object) against the same call made from
Rust inside the extension (`rollgrasp._rust_localize_seconds`: the same inputs converted once,
then `Localizer::new(options)` and `localize` in a loop, in the same optimized build), and
prints both and the overhead. Run from the repository's root after `pip install ./crates/python`:

    python crates/python/bench/overhead.py [--repeats N] [--rounds R]

Each figure is the best over R rounds of the mean of N calls, so that another process's
burst on the machine does not count against either side.
"""

import argparse
import time
from pathlib import Path

import rollgrasp

ROOT = Path(__file__).resolve().parents[3]


def python_seconds(scene, samples, repeats, strategy):
    obj, finger, finger_bar = scene.object, scene.finger, scene.finger_bar
    start = time.perf_counter()
    for _ in range(repeats):
        rollgrasp.localize(obj, finger, finger_bar, samples, strategy=strategy)
    return (time.perf_counter() - start) / repeats


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    # The paper's Figure 6 (readings and rotations) for the global search, and the same scene
    # on a hand that also measures the finger offsets (figure6_fused, noisy) for the fused one.
    scene = rollgrasp.load_scene(ROOT / "fixtures" / "figure6.ron")
    plain = rollgrasp.load_measurements(ROOT / "fixtures" / "figure6.measurements.ron")
    fused = rollgrasp.load_measurements(ROOT / "fixtures" / "figure6_fused.measurements.ron")
    print(f"Figure 6, {len(plain)} samples; best of {args.rounds} rounds of {args.repeats} calls")
    print(f"{'strategy':<10}{'Rust (ms)':>12}{'Python (ms)':>14}{'overhead':>11}")
    for strategy, data in (("fused", fused), ("global", plain)):
        # One call first, so that neither side pays for first-touch costs.
        rollgrasp.localize(scene.object, scene.finger, scene.finger_bar, data, strategy=strategy)
        rust, python = float("inf"), float("inf")
        for _ in range(args.rounds):
            rust = min(rust, rollgrasp._rust_localize_seconds(
                scene.object, scene.finger, scene.finger_bar, data, args.repeats, strategy=strategy))
            python = min(python, python_seconds(scene, data, args.repeats, strategy))
        overhead = 100.0 * (python - rust) / rust
        print(f"{strategy:<10}{1e3 * rust:>12.4f}{1e3 * python:>14.4f}{overhead:>10.2f}%")


if __name__ == "__main__":
    main()
