"""Speed of the library closed loop (`fes_gait.control.tracking.track`): real-time factor.

Scenarios (2 gait cycles each, 1 kHz control, 0.5 ms plant steps): subject01 with measured
ground reactions on the moment-analysis plant; vicon_normal.gcd (../shared, skipped if absent)
on the full passive plant with the contact model; the same with the 94 muscles' passive forces.
Each run is repeated (the first call also pays numba's cached-kernel load); prints the best and
median wall time, microseconds per control step (controller + two plant steps) and the
real-time factor (simulated / wall time) of each. Then the same subject01 run as the lockstep
ROS graph of the demo (player, controller, activation estimator, plant and the bag recorder; the
estimator does not feed back), composed in one process and as separate processes, each checked
bit for bit against the library loop (q, qd, moments, residuals: `identical to the library`); their
loop time runs from the controller's first command (its answer to the initial state) to its
last, as the recorder received them: the control steps between them, without ROS start-up,
discovery and the start-up handshake (reported apart). Beside it, the CPU each of the graph's
processes used per control step over that same loop (sampled from /proc every 50 ms and cut at
the loop's first and last command), so the budget can be read on a loaded machine too, where the
wall time says little. Last line: `real_time_factor_ros_processes: X`. Figures only; nothing is
asserted.

    python benchmarks/closed_loop.py [--repeats N] [--no-ros | --ros-only]
"""

import argparse
import bisect
import os
import pathlib
import shutil
import statistics
import tempfile
import threading
import time

from inputs import SUBJECT01, VICON  # first: it puts the checkout first on sys.path

from fes_gait.control.config import DEFAULT_PLANT_FILE, MOMENT_ANALYSIS_PLANT_FILE  # noqa: E402
from fes_gait.control.tracking import track  # noqa: E402


def with_muscles(folder):
    path = pathlib.Path(folder) / "plant_muscles.yaml"
    path.write_text(DEFAULT_PLANT_FILE.read_text().replace("muscles: false", "muscles: true"))
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    modes = parser.add_mutually_exclusive_group()
    modes.add_argument("--no-ros", action="store_true", help="library mode only")
    modes.add_argument(
        "--ros-only", action="store_true", help="the ROS graph only (composed and processes)"
    )
    args = parser.parse_args(argv)
    if args.ros_only:
        ros_factors(pathlib.Path(tempfile.mkdtemp(prefix="closed_loop_ros_")))
        return
    with tempfile.TemporaryDirectory() as folder:
        scenarios = [
            (
                "subject01, measured ground, moment-analysis plant",
                SUBJECT01,
                "measured",
                MOMENT_ANALYSIS_PLANT_FILE,
            )
        ]
        if VICON is not None:
            scenarios += [
                (
                    "vicon_normal.gcd, contact model, full passive plant",
                    VICON,
                    "model",
                    DEFAULT_PLANT_FILE,
                ),
                (
                    "vicon_normal.gcd, contact model, + 94 muscles (passive)",
                    VICON,
                    "model",
                    with_muscles(folder),
                ),
            ]
        for name, reference, ground, plant_params in scenarios:
            walls, loops = [], []
            for _ in range(args.repeats):
                start = time.perf_counter()
                result = track(reference, cycles=2, ground=ground, plant_params=plant_params)
                walls.append(time.perf_counter() - start)
                loops.append(result.run.wall_time)
            run = result.run
            controls = len(run.t) - 1
            simulated = run.t[-1]
            best = min(loops)
            print(
                f"{name}: {simulated:.3f} s simulated, {controls} control steps, "
                f"{run.steps} plant steps"
            )
            print(
                f"  track() wall best {min(walls):.3f} s, median {statistics.median(walls):.3f} s "
                f"(incl. loading and the reference pipeline)"
            )
            print(f"  loop best {best:.3f} s = {1e6 * best / controls:.0f} us per control step")
            print(
                f"  real_time_factor: {simulated / best:.2f} (median "
                f"{simulated / statistics.median(loops):.2f})"
            )
    if not args.no_ros:
        ros_factors(pathlib.Path(tempfile.mkdtemp(prefix="closed_loop_ros_")))


def _process_label(argv):
    """A node process's name from its command line (a console script runs as `python SCRIPT`)."""
    names = [pathlib.Path(a.decode()).name for a in argv if a]
    if names and names[0].startswith("python") and len(names) > 1:
        names = names[1:]
    return "recorder" if names[:3] == ["fes-gait", "bag", "record"] else names[0]


class ChildCpu:
    """CPU time (user + system) of this process's children, the graph's node processes, sampled
    from /proc every `period_s` on the wall clock the bag's log times use (time.time_ns)."""

    def __init__(self, period_s=0.05):
        self.period_s = period_s
        self.samples = {}  # pid -> (label, [wall ns], [cpu s])
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def _run(self):
        tick = os.sysconf("SC_CLK_TCK")
        me = str(os.getpid())
        own = pathlib.Path("/proc/self/cmdline").read_bytes().split(b"\0")
        while not self._stop.wait(self.period_s):
            now = time.time_ns()
            for entry in os.scandir("/proc"):
                if not entry.name.isdigit():
                    continue
                try:
                    stat = pathlib.Path(entry.path, "stat").read_text()
                    fields = stat[stat.rindex(")") + 2 :].split()
                    if fields[1] != me:  # the parent's pid
                        continue
                    if entry.name not in self.samples:
                        argv = pathlib.Path(entry.path, "cmdline").read_bytes().split(b"\0")
                        if argv == own:
                            continue  # forked, not yet exec'd: named at the next sample
                        self.samples[entry.name] = (_process_label(argv), [], [])
                except (OSError, ValueError, IndexError):
                    continue  # ended between the listing and the read
                _, times, cpu = self.samples[entry.name]
                times.append(now)
                cpu.append((int(fields[11]) + int(fields[12])) / tick)

    def between(self, start_ns, end_ns):
        """{label: CPU seconds between the two wall times} (the samples nearest inside them)."""
        used = {}
        for label, times, cpu in self.samples.values():
            first = bisect.bisect_left(times, start_ns)
            last = bisect.bisect_right(times, end_ns) - 1
            if last > first:
                used[label] = used.get(label, 0.0) + cpu[last] - cpu[first]
        return used


def ros_factors(folder):
    """The subject01 run through the ROS graph, composed and as processes; `folder` (with the
    nodes' logs) is removed after a good run and kept, its path printed, after a failed one."""
    import numpy as np

    from fes_gait.bag import BagReader
    from fes_gait.control.loop import closed_loop
    from fes_gait.control.tracking import prepare_tracking
    from fes_gait.ros_tracking import MOMENTS_TOPIC, run_ros

    setup = prepare_tracking(
        SUBJECT01, cycles=2, ground="measured", plant_params=MOMENT_ANALYSIS_PLANT_FILE
    )
    library = closed_loop(
        setup.plant_model,
        setup.controller,
        setup.stream,
        setup.stream,
        apply_residuals=setup.options.apply_residuals,
        plant_dt=setup.options.step_size,
    )
    factor = None
    for mode in ("composed", "processes"):
        work = pathlib.Path(folder) / mode
        with open(pathlib.Path(folder) / f"{mode}.progress", "w") as quiet, ChildCpu() as cpu:
            run = run_ros(
                setup,
                SUBJECT01,
                plant_params=MOMENT_ANALYSIS_PLANT_FILE,
                work_dir=work,
                composed=mode == "composed",
                out=quiet,
                activation_estimator=True,
            )
        identical = all(
            np.array_equal(getattr(run, name), getattr(library, name))
            for name in ("q", "qd", "joint_moments", "residuals")
        )
        times = [m.log_time_ns for m in BagReader(work / "bag").messages([MOMENTS_TOPIC])]
        loop = (times[-1] - times[0]) * 1e-9
        simulated = run.t[
            -1
        ]  # = (len(run.t) - 1) control periods, as many as between the first and last command
        factor = simulated / loop
        print(
            f"ROS graph (5 nodes), {mode}: {simulated:.3f} s simulated in a {loop:.2f} s loop "
            f"({1e6 * loop / (len(run.t) - 1):.0f} us per control step), "
            f"{run.wall_time:.1f} s with start-up; "
            f"identical to the library: {identical}"
        )
        print(f"  real_time_factor_ros_{mode}: {factor:.3f}")
        controls = len(run.t) - 1
        used = cpu.between(times[0], times[-1])
        print(
            f"  CPU per control step over the loop: {1e6 * sum(used.values()) / controls:.0f} us "
            "in all, "
            + ", ".join(
                f"{label} {1e6 * seconds / controls:.0f}"
                for label, seconds in sorted(used.items())
            )
            + f" (load average {os.getloadavg()[0]:.1f})"
        )
    shutil.rmtree(folder)
    print(f"real_time_factor_ros_processes: {factor:.3f}")


if __name__ == "__main__":
    main()
