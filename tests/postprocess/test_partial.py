"""Results while a sweep runs: `oddsweep snapshot` and `open_partial` (engine/run/snapshot.hpp).

A slow small study runs in the background while the test reads it again and again. What is
asserted is exact: every value a read returns equals the final file's, bit for bit (a
snapshot is built from the same journal records the final file is built from); a job without
a record yet is NaN with status not_run; the number of finished jobs never falls; the run
itself, read while it runs, ends normally (exit code 0) and its file is the same as a run
nobody read (every dataset's values, provenance excluded).
"""

import os
import signal
import socket
import subprocess
import time

import h5py
import numpy as np
import pytest

from conftest import assert_same_values, oddsweep_binary
from postprocess.oddsweep_results import open_partial, open_results, read_series

# 48 odd-block jobs of t_end = 3000 s on one thread: a few seconds, many reads.
SLOW_STUDY = """\
study: slow_partial
model: odd_block
description: a slow small sweep read while it runs
parameters:
  tau_max: 12.0e-3
sweep:
  kappa_a: {linspace: [0.0, 0.03, 6]}
  Gamma: {linspace: [0.002, 0.004, 8]}
integrator:
  t_end: 3000.0
observables: [amplitude, frequency, regime, linear_growth_rate]
record:
  jobs: [0, 7]
output: slow_partial.h5
"""
OBSERVABLES = ["amplitude", "frequency", "regime", "linear_growth_rate"]


def start_run(study, out):
    return subprocess.Popen([str(oddsweep_binary()), "run", str(study), "-o", str(out),
                             "--threads", "1", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def assert_agrees_with_final(read, final):
    """Every job a read has is the final file's, exactly; every other job is NaN, not_run."""
    done = read.status_name.values != "not_run"
    for name in OBSERVABLES:
        assert read[name].dims == final[name].dims
        np.testing.assert_array_equal(read[name].values[done], final[name].values[done])
        assert np.isnan(read[name].values[~done]).all(), name
    np.testing.assert_array_equal(read.status.values[done], final.status.values[done])
    np.testing.assert_array_equal(read.solver_steps.values[done], final.solver_steps.values[done])
    for axis in final.coords:
        np.testing.assert_array_equal(read[axis].values, final[axis].values)
    return int(done.sum())


@pytest.fixture
def slow_study(tmp_path):
    study = tmp_path / "slow.yaml"
    study.write_text(SLOW_STUDY)
    return study


def test_reads_while_a_sweep_runs_equal_the_final_file(slow_study, tmp_path):
    out = tmp_path / "slow.h5"
    run = start_run(slow_study, out)
    reads = []
    try:
        while run.poll() is None:
            if os.path.exists(str(out) + ".journal.study"):
                reads.append(open_partial(out, binary=oddsweep_binary()))
            time.sleep(0.05)
    finally:
        _, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr
    final = open_results(out).load()
    assert (final.status_name.values == "ok").all()
    counts = [assert_agrees_with_final(read, final) for read in reads]
    assert counts == sorted(counts)  # finished jobs are never lost
    partial = [c for c in counts if 0 < c < final.status.size]
    assert len(partial) >= 3, f"too few reads caught the run in progress: {counts}"
    print(f"[ measured ] {len(reads)} reads during the run, finished jobs seen: {counts}")
    # The run read many times is the run nobody read.
    alone = tmp_path / "alone.h5"
    again = start_run(slow_study, alone)
    _, stderr = again.communicate(timeout=300)
    assert again.returncode == 0, stderr
    assert_same_values(out, alone)
    # After the end open_partial reads the final file.
    assert_agrees_with_final(open_partial(out, binary=oddsweep_binary()), final)


def test_an_interrupted_run_reads_as_far_as_it_got(slow_study, tmp_path):
    out = tmp_path / "slow.h5"
    run = start_run(slow_study, out)
    journal = str(out) + ".journal"
    while run.poll() is None and (not os.path.exists(journal)
                                  or os.path.getsize(journal) < 2000):
        time.sleep(0.02)
    run.send_signal(signal.SIGINT)
    _, stderr = run.communicate(timeout=300)
    assert run.returncode == 5, stderr  # interrupted, resumable
    read = open_partial(out, binary=oddsweep_binary())
    snapshot = tmp_path / "snap.h5"
    made = subprocess.run([str(oddsweep_binary()), "snapshot", str(out), "-o", str(snapshot)],
                          capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    assert "jobs)" in made.stderr
    # Refused: the file exists, or is the output of the interrupted run.
    for target, why in [(snapshot, "exists"), (out, "has an interrupted run")]:
        refused = subprocess.run([str(oddsweep_binary()), "snapshot", str(out), "-o", str(target)],
                                 capture_output=True, text=True)
        assert refused.returncode != 0 and why in refused.stderr, refused.stderr
    resumed = subprocess.run([str(oddsweep_binary()), "run", str(slow_study), "-o", str(out),
                              "--threads", "1", "--quiet", "--resume"],
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    final = open_results(out).load()
    done = assert_agrees_with_final(read, final)
    assert 0 < done < final.status.size
    assert_agrees_with_final(open_results(snapshot).load(), final)
    with h5py.File(snapshot, "r") as f:  # the snapshot names where it was made
        assert f["provenance"].attrs["host"] == socket.gethostname()
        assert f["provenance"].attrs["user"] == os.environ.get("USER", "")
    for job in (0, 7):  # the recorded series a snapshot holds are the final file's
        with open_results(snapshot) as s:
            recorded = s.status_name.values.reshape(-1)[job] != "not_run"
        if recorded:
            a, b = read_series(snapshot, job), read_series(out, job)
            for name in b.data_vars:
                np.testing.assert_array_equal(a[name].values, b[name].values)


def test_no_run_and_a_finished_run(slow_study, tmp_path):
    with pytest.raises(RuntimeError, match="no run at"):
        open_partial(tmp_path / "nothing.h5", binary=oddsweep_binary())
    out = tmp_path / "slow.h5"
    run = start_run(slow_study, out)
    _, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr
    made = subprocess.run([str(oddsweep_binary()), "snapshot", str(out), "-o",
                           str(tmp_path / "snap.h5")], capture_output=True, text=True)
    assert made.returncode != 0 and "is finished" in made.stderr, made.stderr
    assert_agrees_with_final(open_partial(out, binary=oddsweep_binary()), open_results(out).load())
