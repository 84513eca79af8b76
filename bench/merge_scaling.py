"""Rows per second of building a results file and of merging shards, against the disk.

For each number of rows (a closed-form model, point_force, on an r x phi grid: 10^4, 10^5,
10^6 jobs, so that the sweep itself costs next to nothing) it times, in one run of this
script on one machine:

  build   `oddsweep run` in one process, 1 thread: the command's wall time less the sweep's
          own seconds as it prints them (which include the journal), i.e. what the run spends
          building the HDF5 file from its journal (and starting up);
  merge   `oddsweep merge` of the same study's 2 .. 256 shards (made by `run --shard i/n`,
          not timed), wall time, and its peak resident memory.

Each row also gives the command's CPU time (user + system; for the build, that of the whole
run, sweep included): on a machine whose disk others share, the wall time of a step that
fsyncs its output waits on them, and the CPU time says how much of it was the step's own.
Each build and merge runs --repeat times (default 3), the merges of one row count taking turns, so
that a burst of load on a shared machine falls on all of them alike: the table gives the
median wall and CPU times and the wall time's spread (least to most); the ratios are of
medians.

With --virtual each merge row is followed by one of `oddsweep merge --virtual` of the same
shards (HDF5 virtual datasets over the shards' rows, which it reads and checks but does not
copy), compared with the single run alike, its time also over the copying merge's ("/ copy"),
and below the table what reading each file costs: `oddsweep info`, and h5py reading u_y whole.
--rows and --shards choose the row and shard counts (default: all of them, or --quick's).

Beside them it measures the disk's sequential write speed (a file of 256 MiB written in
1 MiB blocks and fsynced, as the merge fsyncs its output), so each row shows the merged
file's bytes per second over the disk's. Every merged file is compared with the single run's,
dataset by dataset, by value (NaN equal to NaN): a merge that differs is reported, not timed.
The targets of issue 27 are printed below the table: 10^6 rows from 2 shards within 1.5x the
build, 256 shards within 2x of 2 shards.

    /usr/bin/python3 bench/merge_scaling.py --build-dir build [--quick] [--keep DIR]
                                            [--repeat N] [--virtual] [--rows 1000000]
                                            [--shards 2,256]

A few minutes on 2 idle cores (making 256 shards of 10^6 jobs is most of it); --quick: 10^4
and 10^5 rows, 2 and 16 shards.
"""

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

GRIDS = {10**4: (100, 100), 10**5: (250, 400), 10**6: (1000, 1000)}
STUDY = """study: merge_bench_{rows}
model: point_force
description: closed-form rows for the build and merge benchmark
parameters: {{E: 1.0, nu: 1.0, nu_o: 0.2, F: 1.0}}
sweep:
  r: {{linspace: [0.02, 1.0, {nr}]}}
  phi: {{linspace: [-1.5, 1.5, {nphi}]}}
output: merge_bench.h5
"""


def disk_write_speed(folder, size=256 << 20, block=1 << 20):
    """Bytes per second of a sequential write of `size` bytes, fsynced."""
    path = os.path.join(folder, "disk_speed.bin")
    data = os.urandom(block)
    start = time.perf_counter()
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        for _ in range(size // block):
            os.write(fd, data)
        os.fsync(fd)
    finally:
        os.close(fd)
    seconds = time.perf_counter() - start
    os.remove(path)
    return size / seconds


def run_child(command):
    """Runs a command: its wall time, peak resident memory and CPU time (by wait4)."""
    start = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE)
    err = child.stderr.read().decode()
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    seconds = time.perf_counter() - start
    if child.returncode != 0:
        sys.exit("merge_scaling: %s failed (%d):\n%s"
                 % (" ".join(command), child.returncode, err))
    return seconds, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime, err


def same_values(a, b):
    """'' when every dataset outside /provenance holds the same values, else the first."""
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        names = []
        fa.visititems(lambda n, o: names.append(n)
                      if isinstance(o, h5py.Dataset)
                      and not n.startswith("provenance") else None)
        for name in names:
            if name not in fb:
                return name
            x, y = fa[name][...], fb[name][...]
            if x.shape != y.shape or x.dtype != y.dtype:
                return name
            nan = x.dtype.kind == "f"
            if not np.array_equal(x, y, equal_nan=nan):
                return name
    return ""


def h5py_read_seconds(path, name):
    """Seconds h5py takes to read one dataset whole (a virtual one through its shards)."""
    start = time.perf_counter()
    with h5py.File(path, "r") as f:
        f[name][()]
    return time.perf_counter() - start


def make_shards(binary, study, folder, count):
    os.makedirs(folder, exist_ok=True)
    files = [os.path.join(folder, "shard%d.h5" % i) for i in range(count)]
    pending = [(i, f) for i, f in enumerate(files) if not os.path.exists(f)]
    running = []
    while pending or running:
        while pending and len(running) < 2:
            i, f = pending.pop(0)
            running.append(subprocess.Popen(
                [binary, "run", study, "-o", f, "--threads", "1", "--quiet",
                 "--shard", "%d/%d" % (i, count)]))
        running[0].wait()
        if running[0].returncode != 0:
            sys.exit("merge_scaling: a shard run failed")
        running.pop(0)
    return files


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build-dir", default="build")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--keep", help="folder for the files (kept)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each merge")
    parser.add_argument("--virtual", action="store_true",
                        help="also time `merge --virtual` of the same shards")
    parser.add_argument("--rows", help="row counts, comma-separated (of %s)"
                        % ", ".join(map(str, GRIDS)))
    parser.add_argument("--shards", help="shard counts, comma-separated")
    args = parser.parse_args()
    binary = os.path.abspath(os.path.join(args.build_dir, "oddsweep"))
    row_counts = [10**4, 10**5] if args.quick else [10**4, 10**5, 10**6]
    shard_counts = [2, 16] if args.quick else [2, 16, 64, 256]
    if args.rows:
        row_counts = [int(n) for n in args.rows.split(",")]
        if not set(row_counts) <= set(GRIDS):
            sys.exit("merge_scaling: --rows takes %s" % ", ".join(map(str, GRIDS)))
    if args.shards:
        shard_counts = [int(n) for n in args.shards.split(",")]
    folder = args.keep or tempfile.mkdtemp(prefix="oddsweep_merge_bench_")
    os.makedirs(folder, exist_ok=True)
    disk = disk_write_speed(folder)
    print("merge_scaling: disk sequential write %.0f MB/s (256 MiB, fsynced), load %s"
          % (disk / 1e6, " ".join("%.1f" % x for x in os.getloadavg())))
    header = ("| rows | shards | step | s (spread) | cpu s | rows/s | MB/s out | of disk "
              "| peak MiB | / build | / 2 shards |")
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    targets, reads = [], []
    for rows in row_counts:
        nr, nphi = GRIDS[rows]
        study = os.path.join(folder, "study%d.yaml" % rows)
        with open(study, "w") as out:
            out.write(STUDY.format(rows=rows, nr=nr, nphi=nphi))
        single = os.path.join(folder, "single%d.h5" % rows)
        builds, run_cpus, peak = [], [], 0.0
        for _ in range(args.repeat):
            if os.path.exists(single):
                os.remove(single)
            wall, run_peak, cpu, err = run_child([binary, "run", study, "-o", single,
                                                  "--threads", "1"])
            builds.append(wall - float(re.search(r"jobs in ([0-9.]+) s", err).group(1)))
            run_cpus.append(cpu)
            peak = max(peak, run_peak)
        build = statistics.median(builds)
        size = os.path.getsize(single)
        print("| %d | 1 | build | %.2f (%.2f-%.2f) | (run: %.2f) | %.0f | %.0f | %.1f%% | %.0f "
              "| 1 | |" % (rows, build, min(builds), max(builds), statistics.median(run_cpus),
                           rows / build, size / build / 1e6, 100 * size / build / disk, peak))
        folders = {count: os.path.join(folder, "shards%d_%d" % (rows, count))
                   for count in shard_counts}
        files = {count: make_shards(binary, study, folders[count], count)
                 for count in shard_counts}
        merged = {count: os.path.join(folder, "merged%d_%d.h5" % (rows, count))
                  for count in shard_counts}
        walls = {count: [] for count in shard_counts}
        cpus = {count: [] for count in shard_counts}
        peaks = {count: 0.0 for count in shard_counts}
        for _ in range(args.repeat):  # the shard counts take turns
            for count in shard_counts:
                if os.path.exists(merged[count]):
                    os.remove(merged[count])
                wall, peak, cpu, _ = run_child([binary, "merge", *files[count], "-o",
                                                merged[count], "--quiet"])
                walls[count].append(wall)
                cpus[count].append(cpu)
                peaks[count] = max(peaks[count], peak)
        two = two_cpu = None
        for count in shard_counts:
            differs = same_values(merged[count], single)
            if differs:
                print("| %d | %d | merge | DIFFERS from the single run in /%s |"
                      % (rows, count, differs))
                continue
            wall = statistics.median(walls[count])
            cpu = statistics.median(cpus[count])
            two = wall if count == 2 else two
            two_cpu = cpu if count == 2 else two_cpu
            print("| %d | %d | merge | %.2f (%.2f-%.2f) | %.2f | %.0f | %.0f | %.1f%% | %.0f "
                  "| %.2f | %s |"
                  % (rows, count, wall, min(walls[count]), max(walls[count]), cpu,
                     rows / wall, size / wall / 1e6, 100 * size / wall / disk, peaks[count],
                     wall / build, "%.2f" % (wall / two) if two else ""))
            if args.virtual:
                virtual = merged[count] + ".virtual.h5"
                v_wall, v_peak, v_cpu, _ = run_child([binary, "merge", *files[count], "-o",
                                                      virtual, "--quiet", "--virtual"])
                differs = same_values(single, virtual)
                print("| %d | %d | merge --virtual | %.2f | %.2f | %.0f | %s | %s | %.0f | %.2f "
                      "| / copy %.2f |"
                      % (rows, count, v_wall, v_cpu, rows / v_wall,
                         "%.2f MB file" % (os.path.getsize(virtual) / 1e6),
                         "DIFFERS in /" + differs if differs else "same values", v_peak,
                         v_wall / build, v_wall / wall))
                info = [run_child([binary, "info", f])[0] for f in (merged[count], virtual)]
                read = [h5py_read_seconds(f, "u_y") for f in (merged[count], virtual)]
                reads.append("%d rows, %d shards, copy / virtual: info %.2f / %.2f s, "
                             "h5py u_y %.2f / %.2f s" % (rows, count, *info, *read))
                os.remove(virtual)
            if rows == max(row_counts) and count == 2:
                targets.append("%d rows, 2 shards: merge / build = %.2f (target <= 1.5)"
                               % (rows, wall / build))
            if rows == max(row_counts) and count == max(shard_counts) and two:
                targets.append("%d rows, %d shards: merge / 2 shards' = %.2f (target <= 2);"
                               " in CPU time %.2f" % (rows, count, wall / two, cpu / two_cpu))
        if not args.keep:
            for count in shard_counts:
                shutil.rmtree(folders[count])
                os.remove(merged[count])
    print("\n".join(reads + targets))
    if not args.keep:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
