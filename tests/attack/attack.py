#!/usr/bin/python3
"""Attacks the `oddsweep` executable with new inputs of every kind a reliability review uses,
and reports each finding: a crash (a negative exit code: killed by a signal), an internal
error (exit 4), a hang (over 10 s), a rejected study that does not name file:line:col, a
finished job lost or a result that differs from an uninterrupted run, or a write outside the
output the user named.

The attacks (each draws its inputs from one seeded random generator, so a finding replays):
  studies    mutated study files (configs/, tests/data/) through `validate` and `run --dry-run`
  outputs    study `output:` values and symbolic links aimed at a victim file, run for real
  kills      kill -9 at a random moment, then `--resume`: the file equals one uninterrupted run
  journals   damaged journals (flipped bytes, zeroed pages, cuts, garbage) through `--resume`
  shards     damaged shards through `merge`, `info` and `status`
  slurm      control characters and shell syntax in every `slurm` option
  writers    the -o of merge, snapshot, search and run (with and without --overwrite) aimed at
             a live (stopped) or interrupted run's journal, lock, partial, study copy and study
             file, an unrelated journal, a text file: each refused and unchanged, and the run
             then finishes or resumes to the uninterrupted values
  damaged_reuse  `run --reuse` of a results file with a changed value or flipped bits: refused
             without leaving a journal or lock, or run to the true values
  reuse      `--reuse` of files edited where no check looked (study_text, study_sha256,
             refined points, rows' settings) or recomputed by --retry-failed with other settings
  integrator_reuse  sweeps that change the state size between jobs, with every integrator method
             and linear solver, on one thread and two (a crash, exit 4, or values that differ)
  signals    SIGTERM/SIGINT in every stage, closed pipes, `ulimit -f`, signals under mpirun
  thresholds random brackets, scans, xtol and budgets of a threshold block, run for real:
             a found point in its bracket at xtol, a point not found NaN, named, exit 6
  limits     huge counts (threads, shards, axis lengths, max_steps, max_jobs near 2^53 and 2^63),
             tiny sample_dt and record_dt, oversized derived expressions, --reuse of a device,
             a FIFO or a folder, under a 2 GB address-space limit: refused with exit 2
             (file:line:col for a study) or run, never a crash, an exit 4 or a file left behind

    tests/attack/attack.py [--trials N] [--seed S] [--only KIND ...] [--binary PATH]

prints one line per attack (inputs tried, findings) and each finding with the input that
caused it, kept under the working folder's findings/; exits 1 when anything was found.
"""
from __future__ import annotations

import argparse
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HANG_SECONDS = 10.0
EXIT_INTERNAL = 4
BLOCK_SMALL = ROOT / "tests/data/studies/block_small.yaml"

# Pieces of YAML and of values that parsers and checkers get wrong.
TOKENS = [
    ",", "- ", "{", "}", "[", "]", ": ", "&a ", "*a", "<<: *a", "!!binary ", "!!str ", "? ",
    "|", ">", "#", "'", '"', "\t", "\x00", "\r", "\n", "\n,", "---\n", "...\n", "%YAML 1.2\n",
    "1e999", "-1e999", ".nan", ".inf", "-0", "0x7fffffffffffffff", "9223372036854775808",
    "-9223372036854775809", "1e-320", "~", "null", "true", "[]", "{}", "[[[[[[[[[[[[[[[[",
    "x" * 5000, "é\u202e", "\ufeff", "{linspace: [0, 1, 1000000000]}", "{logspace: [0, -1, 3]}",
    "{range: [0, 1, 0]}", "{linspace: [1, 1, 5]}", "data: /dev/zero", "data: /proc/self/environ",
    "data: /etc/shadow", "output: /dev/null", "output: ../../../../etc/passwd",
    "study: " + "n" * 300, "threads: -1", "t_end: -5", "max_steps: 0", "jobs: [999999999]",
]


@dataclass
class Result:
    code: int | None  # None: killed after HANG_SECONDS
    seconds: float
    stderr: str


@dataclass
class Finding:
    attack: str
    what: str
    command: list[str]
    kept: list[Path] = field(default_factory=list)


class Attacker:
    def __init__(self, binary: Path, work: Path, seed: int) -> None:
        self.binary = binary
        self.work = work
        self.random = random.Random(seed)
        self.findings: list[Finding] = []
        self.tried: dict[str, int] = {}
        self._counter = 0
        self.reference_seconds = 1.5  # until reference() has timed the slow study

    # ---- running ------------------------------------------------------------------------
    def run(self, args: list[str], cwd: Path, timeout: float = HANG_SECONDS, **popen) -> Result:
        start = time.monotonic()
        process = subprocess.Popen([str(self.binary), *args], cwd=cwd, stdin=subprocess.DEVNULL,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                   start_new_session=True, **popen)
        try:
            _, err = process.communicate(timeout=timeout)
            code: int | None = process.returncode
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            _, err = process.communicate()
            code = None
        return Result(code, time.monotonic() - start, err.decode("utf-8", "replace"))

    def fresh_dir(self, name: str) -> Path:
        self._counter += 1
        path = self.work / f"{name}_{self._counter}"
        path.mkdir(parents=True)
        return path

    def check(self, attack: str, args: list[str], result: Result, inputs: list[Path]) -> bool:
        """Records a crash, an internal error or a hang; True when the result is one."""
        if result.code is None:
            what = f"hang: still running after {HANG_SECONDS:.0f} s"
        elif result.code < 0:
            what = f"crash: killed by signal {-result.code}"
        elif result.code == EXIT_INTERNAL:
            what = "internal error (exit 4): " + result.stderr.strip()[-300:]
        else:
            return False
        self.find(attack, what, args, inputs)
        return True

    def find(self, attack: str, what: str, args: list[str], inputs: list[Path]) -> None:
        kept_dir = self.work / "findings" / f"{attack}_{len(self.findings)}"
        kept_dir.mkdir(parents=True, exist_ok=True)
        kept = []
        for path in inputs:
            if path.is_file():
                shutil.copy(path, kept_dir / path.name)
                kept.append(kept_dir / path.name)
        self.findings.append(Finding(attack, what, args, kept))

    def count(self, attack: str) -> None:
        self.tried[attack] = self.tried.get(attack, 0) + 1

    # ---- studies ------------------------------------------------------------------------
    def mutate(self, text: str) -> str:
        for _ in range(self.random.randint(1, 4)):
            kind = self.random.randrange(6)
            at = self.random.randint(0, len(text))
            if kind == 0:  # insert a token
                text = text[:at] + self.random.choice(TOKENS) + text[at:]
            elif kind == 1:  # delete a stretch
                text = text[:at] + text[at + self.random.randint(1, 40):]
            elif kind == 2 and text:  # flip a byte
                at = min(at, len(text) - 1)
                text = (text[:at] + chr(ord(text[at]) ^ (1 << self.random.randrange(7)))
                        + text[at + 1:])
            elif kind == 3:  # duplicate a line
                lines = text.splitlines(keepends=True)
                if lines:
                    i = self.random.randrange(len(lines))
                    lines.insert(i, lines[i])
                    text = "".join(lines)
            elif kind == 4:  # replace a value after a colon
                colons = [m.end() for m in re.finditer(r": ", text)]
                if colons:
                    at = self.random.choice(colons)
                    end = text.find("\n", at)
                    end = len(text) if end < 0 else end
                    text = text[:at] + self.random.choice(TOKENS).strip("\n") + text[end:]
            else:  # swap two lines
                lines = text.splitlines(keepends=True)
                if len(lines) > 1:
                    i, j = self.random.sample(range(len(lines)), 2)
                    lines[i], lines[j] = lines[j], lines[i]
                    text = "".join(lines)
        return text

    def attack_studies(self, trials: int) -> None:
        # The studies keep their folders (a copy), so that relative data files resolve.
        copy = self.work / "tree"
        if not copy.exists():
            shutil.copytree(ROOT / "configs", copy / "configs")
            shutil.copytree(ROOT / "tests/data", copy / "tests/data")
            (copy / "results").mkdir()
        seeds = (sorted((copy / "configs").glob("*.yaml"))
                 + sorted((copy / "tests/data").rglob("*.yaml")))
        location = re.compile(r"[^\s:]+:\d+:\d+")
        for _ in range(trials):
            seed = self.random.choice(seeds)
            mutated = seed.with_name(f"mutated_{self._counter}.yaml")
            self._counter += 1
            mutated.write_bytes(self.mutate(seed.read_text()).encode("utf-8", "surrogatepass"))
            for args in (["validate", mutated.name], ["run", mutated.name, "--dry-run"]):
                self.count("studies")
                result = self.run(args, mutated.parent)
                if self.check("studies", args, result, [mutated]):
                    continue
                if result.code == 2 and not location.search(result.stderr):
                    self.find("studies",
                              "rejected without file:line:col: " + result.stderr.strip()[:300],
                              args, [mutated])
                if len(result.stderr) > 20000:
                    self.find("studies", f"a {len(result.stderr)}-character message", args,
                              [mutated])
            mutated.unlink()

    # ---- outputs and symbolic links -----------------------------------------------------
    def attack_outputs(self, trials: int) -> None:
        base = BLOCK_SMALL.read_text()
        for _ in range(trials):
            folder = self.fresh_dir("outputs")
            study_dir = folder / "studies"
            study_dir.mkdir()
            victim = folder / "victim.txt"
            victim.write_text("the user's notes\n")
            # An output value that leaves the study's folder, or a link where a file is made.
            links = ["results/out.h5", "results/out.h5.lock", "results/out.h5.partial",
                     "results/out.h5.journal", "results/out.h5.journal.study"]
            outputs = ["../victim.txt", str(victim), f"../../{folder.name}/victim.txt"]
            choice = self.random.randrange(len(outputs) + len(links))
            output_value = outputs[choice] if choice < len(outputs) else "results/out.h5"
            link_at = links[choice - len(outputs)] if choice >= len(outputs) else None
            study = study_dir / "s.yaml"
            study.write_text(re.sub(r"output: .*", f"output: {output_value}", base))
            if link_at:
                (study_dir / "results").mkdir(exist_ok=True)
                (study_dir / link_at).symlink_to(victim)
            args = ["run", "s.yaml", "--threads", "2", "--quiet"]
            if self.random.random() < 0.3:
                args.append("--overwrite")
            self.count("outputs")
            result = self.run(args, study_dir, timeout=60)
            if self.check("outputs", args, result, [study]):
                continue
            if (victim.is_symlink() or not victim.is_file()
                    or victim.read_text() != "the user's notes\n"):
                self.find("outputs", "wrote through to a file it was not named "
                          f"(output: {output_value}, link at {link_at})", args, [study])

    # ---- kill -9 and resume -------------------------------------------------------------
    def slow_study(self, folder: Path) -> Path:
        study = folder / "slow.yaml"
        text = BLOCK_SMALL.read_text().replace("48]", "160]").replace("t_end: 20.0", "t_end: 150.0")
        study.write_text(re.sub(r"output: .*", "output: out.h5", text))
        return study

    def reference(self) -> Path:
        """The slow study's uninterrupted results; its run time is kept in
        self.reference_seconds (the kills fall within it)."""
        folder = self.work / "reference"
        out = folder / "out.h5"
        if not out.exists():
            folder.mkdir(exist_ok=True)
            self.slow_study(folder)
            result = self.run(["run", "slow.yaml", "--threads", "2", "--quiet"], folder,
                              timeout=600)
            if result.code != 0:
                raise RuntimeError("the reference run failed: " + result.stderr)
            self.reference_seconds = result.seconds
        return out

    def killed_run(self, folder: Path) -> float:
        """Starts the slow study and kills it with SIGKILL at a random moment within the
        reference run's time (so on a fast machine too the kill finds a run); seconds run."""
        self.slow_study(folder)
        delay = self.random.uniform(0.02, 0.9) * self.reference_seconds
        process = subprocess.Popen(
            [str(self.binary), "run", "slow.yaml", "--threads", "2", "--quiet"],
            cwd=folder, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            process.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
        return delay

    def same_results(self, a: Path, b: Path) -> str:
        """'' when every dataset outside /provenance holds the same values; else what differs."""
        def datasets(path: Path) -> dict[str, np.ndarray]:
            found: dict[str, np.ndarray] = {}
            with h5py.File(path, "r") as f:
                def visit(name: str, obj) -> None:
                    if isinstance(obj, h5py.Dataset) and not name.startswith("provenance"):
                        found[name] = obj[()]
                f.visititems(visit)
            return found
        try:
            x, y = datasets(a), datasets(b)
        except OSError as error:
            return f"cannot read: {error}"
        if x.keys() != y.keys():
            return f"datasets differ: {sorted(x.keys() ^ y.keys())[:5]}"
        for name in x:
            u, v = x[name], y[name]
            if u.dtype.kind == "f":
                if u.shape != v.shape or not np.array_equal(u, v, equal_nan=True):
                    return f"values of {name} differ"
            elif u.shape != v.shape or not np.array_equal(u, v):
                return f"values of {name} differ"
        return ""

    def attack_kills(self, trials: int) -> None:
        reference = self.reference()
        for _ in range(trials):
            folder = self.fresh_dir("kills")
            delay = self.killed_run(folder)
            args = ["run", "slow.yaml", "--threads", "2", "--quiet"]
            if (folder / "out.h5.journal").exists():
                args.append("--resume")
            self.count("kills")
            result = self.run(args, folder, timeout=600)
            if self.check("kills", args, result, [folder / "slow.yaml"]):
                continue
            if result.code != 0:
                self.find("kills", f"resume after a kill at {delay:.2f} s failed "
                          f"(exit {result.code}): " + result.stderr.strip()[:300], args, [])
                continue
            difference = self.same_results(folder / "out.h5", reference)
            if difference:
                self.find("kills", f"resume after a kill at {delay:.2f} s: {difference}", args,
                          [folder / "out.h5"])

    # ---- damaged journals ---------------------------------------------------------------
    def finished_jobs(self, folder: Path) -> int:
        result = subprocess.run([str(self.binary), "status", "out.h5"], cwd=folder,
                                capture_output=True, text=True, timeout=HANG_SECONDS)
        match = re.search(r"jobs: (\d+) done", result.stdout)
        return int(match.group(1)) if match else -1

    def damage(self, data: bytearray, header: int) -> tuple[bytearray, str, bool]:
        """A damaged copy, what was done, and whether records past `header` were hit."""
        kind = self.random.randrange(6)
        size = len(data)
        if kind == 0 and size > header:
            at = self.random.randrange(header, size)
            data[at] ^= 1 << self.random.randrange(8)
            return data, f"flipped a bit at byte {at}", True
        if kind == 1 and size > header:
            page = self.random.randrange(header // 4096, size // 4096 + 1) * 4096
            end = min(size, page + 4096)
            data[page:end] = bytes(end - page)
            return data, f"zeroed bytes {page}..{end}", end > max(page, header)
        if kind == 2:
            at = self.random.randrange(0, size)
            return data[:at], f"cut at byte {at}", False
        if kind == 3:
            return data + bytes(8 * self.random.randint(1, 512)), "appended zeros", False
        if kind == 4:
            garbage = bytes(self.random.randrange(256) for _ in range(self.random.randint(1, 300)))
            return data + garbage, "appended garbage", False
        at = self.random.randrange(0, min(size, header))
        data[at] ^= 1 << self.random.randrange(8)
        return data, f"flipped a bit of the header at byte {at}", False

    def attack_journals(self, trials: int) -> None:
        reference = self.reference()
        for _ in range(trials):
            folder = self.fresh_dir("journals")
            self.killed_run(folder)
            journal = folder / "out.h5.journal"
            if not journal.exists():
                continue
            done_before = self.finished_jobs(folder)
            data = bytearray(journal.read_bytes())
            # a frame's magic (engine/run/journal.cpp): the header ends
            first_frame = data.find(b"ORow")
            damaged, what, hit_records = self.damage(data,
                                                     first_frame if first_frame > 0 else len(data))
            journal.write_bytes(bytes(damaged))
            kept = folder / "damaged.journal"
            kept.write_bytes(bytes(damaged))
            self.count("journals")
            for args in (["status", "out.h5"], ["info", "out.h5"]):
                result = self.run(args, folder)
                self.check("journals", args + [f"({what})"], result, [kept])
            args = ["run", "slow.yaml", "--resume", "--threads", "2"]
            result = self.run(args, folder, timeout=600)
            if self.check("journals", args + [f"({what})"], result, [kept]):
                continue
            if result.code == 0:
                difference = self.same_results(folder / "out.h5", reference)
                if difference:
                    self.find("journals", f"{what}: resumed file differs: {difference}", args,
                              [kept])
                match = re.search(r"\((\d+) already done\)", result.stderr)
                already = int(match.group(1)) if match else -1
                reported = "journal" in result.stderr and ("dropped" in result.stderr
                                                           or "damaged" in result.stderr)
                if hit_records and done_before >= 0 and already < done_before - 1 and not reported:
                    self.find("journals", f"{what}: {done_before - already} of {done_before} "
                              "finished jobs dropped without a word", args, [kept])
            elif result.code not in (2, 3):
                self.find("journals",
                          f"{what}: resume exited {result.code}: {result.stderr.strip()[:200]}",
                          args, [kept])

    # ---- damaged shards -----------------------------------------------------------------
    def attack_shards(self, trials: int) -> None:
        folder = self.work / "shards"
        if not folder.exists():
            folder.mkdir()
            shutil.copy(BLOCK_SMALL, folder / "s.yaml")
            for args in (["run", "s.yaml", "-o", "whole.h5"],
                         ["run", "s.yaml", "-o", "s0.h5", "--shard", "0/2"],
                         ["run", "s.yaml", "-o", "s1.h5", "--shard", "1/2"]):
                result = self.run(args + ["--quiet", "--threads", "2"], folder, timeout=120)
                if result.code != 0:
                    raise RuntimeError("making the shards failed: " + result.stderr)
        original = (folder / "s0.h5").read_bytes()
        for trial in range(trials):
            data = bytearray(original)
            kind = self.random.randrange(4)
            if kind == 0:
                for _ in range(self.random.choice([1, 4, 32])):
                    data[self.random.randrange(len(data))] ^= 1 << self.random.randrange(8)
                what = "flipped bits"
            elif kind == 1:
                at = self.random.randrange(len(data))
                data[at:at + 512] = bytes(len(data[at:at + 512]))
                what = f"zeroed 512 bytes at {at}"
            elif kind == 2:
                data = data[: self.random.randrange(len(data))]
                what = "cut short"
            else:
                at = self.random.randrange(len(data) - 8)
                data[at:at + 8] = self.random.choice([b"\xff" * 8, b"\x00" * 7 + b"\x01",
                                                      b"\x7f" + b"\xff" * 7])
                what = f"an extreme 8-byte number at {at}"
            damaged = folder / f"damaged_{trial}.h5"
            damaged.write_bytes(bytes(data))
            merged = folder / "merged.h5"
            merged.unlink(missing_ok=True)
            self.count("shards")
            for args in (["info", damaged.name], ["status", damaged.name]):
                self.check("shards", args + [f"({what})"], self.run(args, folder), [damaged])
            args = ["merge", damaged.name, "s1.h5", "-o", "merged.h5", "--quiet"]
            result = self.run(args, folder, timeout=60)
            if (not self.check("shards", args + [f"({what})"], result, [damaged])
                    and result.code == 0):
                difference = self.same_results(merged, folder / "whole.h5")
                if difference:
                    self.find("shards", f"{what}: merge exited 0 but {difference}", args, [damaged])
            damaged.unlink()

    # ---- slurm --------------------------------------------------------------------------
    def attack_slurm(self, trials: int) -> None:
        folder = self.fresh_dir("slurm")
        shutil.copy(BLOCK_SMALL, folder / "s.yaml")
        payloads = ["p\ntouch PWNED", "p\rtouch PWNED", "p;touch PWNED", "$(touch PWNED)",
                    "`touch PWNED`", "p' ; touch PWNED; '", 'p" ; touch PWNED; "', "p\x00x",
                    "\u2028touch PWNED", "-x" * 3000, "--wrap=touch PWNED", "p #",
                    "../../../../tmp/PWNED"]
        options = ["--time", "--merge-time", "--partition", "--account", "--mem", "--qos",
                   "--constraint", "--sbatch-line", "--dir", "-o"]
        for _ in range(trials):
            option = self.random.choice(options)
            payload = self.random.choice(payloads)
            target = folder / f"out_{self._counter}"
            self._counter += 1
            args = ["slurm", "s.yaml", "--tasks", "2", "--cpus-per-task", "1", "--time", "10",
                    "--dir", str(target)]
            if option in ("--time", "--dir"):
                args[args.index(option) + 1] = payload
            else:
                args += [option, payload]
            self.count("slurm")
            try:
                result = self.run(args, folder)
            except ValueError:  # a NUL byte cannot reach an argument vector
                continue
            if self.check("slurm", args, result, []):
                continue
            for script in folder.rglob("*.sh"):
                lines = script.read_text(errors="replace").splitlines()
                if any(line.strip() == "touch PWNED" or line.startswith("touch PWNED")
                       for line in lines):
                    self.find("slurm", f"{option} {payload!r} put a command into {script.name}",
                              args, [script])
            # A --dir payload names the folder asked for (../../../../tmp/PWNED is /tmp/PWNED):
            # that one is the command's to make; a command run from a script makes a file.
            asked = (folder / payload).resolve() if option == "--dir" else None
            outside = [p for p in Path("/tmp").glob("PWNED*") if p.resolve() != asked]
            if outside or (folder / "PWNED").exists():
                self.find("slurm", f"{option} {payload!r} wrote outside --dir", args, [])
            if asked and asked.name == "PWNED" and asked.is_dir():
                shutil.rmtree(asked)

    # ---- every writer's -o aimed at a live or interrupted run's files --------------------
    def writers_fixture(self) -> Path:
        """A study with a threshold (for `search`), its results, its two shards, and a slower
        variant with the slower variant's uninterrupted results, made once."""
        folder = self.work / "writers"
        if not (folder / "slow_reference.h5").exists():
            folder.mkdir(parents=True, exist_ok=True)
            text = BLOCK_SMALL.read_text() + "threshold: {parameter: xi, bracket: [0.5, 1.5]}\n"
            (folder / "s.yaml").write_text(text)
            (folder / "slow.yaml").write_text(text.replace("t_end: 20.0", "t_end: 600.0"))
            for args in (["run", "s.yaml", "-o", "results.h5"],
                         ["run", "s.yaml", "-o", "s0.h5", "--shard", "0/2"],
                         ["run", "s.yaml", "-o", "s1.h5", "--shard", "1/2"],
                         ["run", "slow.yaml", "-o", "slow_reference.h5"]):
                result = self.run(args + ["--quiet", "--threads", "2"], folder, timeout=120)
                if result.code != 0:
                    raise RuntimeError("making the writers' inputs failed: " + result.stderr)
        return folder

    def attack_writers(self, trials: int) -> None:
        fixture = self.writers_fixture()
        for _ in range(trials):
            folder = self.fresh_dir("writers")
            for name in ("s.yaml", "slow.yaml", "results.h5", "s0.h5", "s1.h5"):
                shutil.copy(fixture / name, folder / name)
            journal = folder / "out.h5.journal"
            run = ["run", "slow.yaml", "-o", "out.h5", "--threads", "1", "--quiet"]
            live = self.random.random() < 0.5
            process = None
            if live:  # a run stopped by SIGSTOP once it has journaled rows: live, standing still
                process = subprocess.Popen([str(self.binary), *run], cwd=folder,
                                           stderr=subprocess.DEVNULL, start_new_session=True)
                deadline = time.monotonic() + HANG_SECONDS
                while time.monotonic() < deadline and (not journal.exists()
                                                       or journal.stat().st_size < 2000):
                    time.sleep(0.01)
                process.send_signal(signal.SIGSTOP)
            else:
                rows = self.random.randint(0, 40)
                fault = dict(os.environ, ODDSWEEP_FAULT=f"after_records:{rows}")
                subprocess.run([str(self.binary), *run], cwd=folder, stderr=subprocess.DEVNULL,
                               timeout=60, env=fault)
            state = "live" if live else "interrupted"
            if journal.exists():
                shutil.copy(journal, folder / "unrelated.bin")  # a journal by its content only
            (folder / "notes.txt").write_text("the user's notes\n")
            targets = ["out.h5.journal", "out.h5.lock", "out.h5.partial", "out.h5.journal.study",
                       "slow.yaml", "s.yaml", "unrelated.bin", "notes.txt", "out.h5"]
            commands = {"merge": ["merge", "s0.h5", "s1.h5"], "snapshot": ["snapshot", "out.h5"],
                        "search": ["search", "results.h5"], "run": ["run", "s.yaml"]}
            for _ in range(10):
                target = self.random.choice(targets)
                command = self.random.choice(sorted(commands))
                overwrite = target != "notes.txt" and self.random.random() < 0.5
                args = commands[command] + ["-o", target, "--quiet"] + ["--overwrite"] * overwrite
                path = folder / target
                before = path.read_bytes() if path.exists() else None
                self.count("writers")
                result = self.run(args, folder, timeout=60)
                if self.check("writers", args, result, []):
                    continue
                after = path.read_bytes() if path.exists() else None
                if result.code == 0 or after != before:
                    self.find("writers", f"{command} -o {target} of the {state} run: exit "
                              f"{result.code}, {'changed' if after != before else 'unchanged'}",
                              args, [])
            if process is not None:
                process.send_signal(signal.SIGCONT)
                code = process.wait(timeout=120)
                what = f"the live run, after the writers, exited {code}"
            else:
                result = self.run(["run", "slow.yaml", "-o", "out.h5", "--threads", "2", "--resume",
                                   "--quiet"], folder, timeout=120)
                code = result.code
                what = (f"the interrupted run's --resume, after the writers, exited {code}: "
                        + result.stderr[:200])
            if code != 0:
                self.find("writers", what, ["run", "slow.yaml", "-o", "out.h5"], [])
                continue
            difference = self.same_results(folder / "out.h5", fixture / "slow_reference.h5")
            if difference:
                self.find("writers", f"the {state} run's file after the writers: {difference}",
                          ["run", "slow.yaml", "-o", "out.h5"], [folder / "out.h5"])

    # ---- --reuse of a damaged file ------------------------------------------------------
    def attack_damaged_reuse(self, trials: int) -> None:
        fixture = self.writers_fixture()
        original = (fixture / "results.h5").read_bytes()
        for _ in range(trials):
            folder = self.fresh_dir("damaged_reuse")
            shutil.copy(fixture / "s.yaml", folder / "s.yaml")
            damaged = folder / "earlier.h5"
            damaged.write_bytes(original)
            if self.random.random() < 0.5:  # a stored value changed: its row's checksum fails
                with h5py.File(damaged, "r+") as f:
                    name = self.random.choice(["amplitude", "frequency", "solver_steps", "status"])
                    values = f[name][...]
                    at = self.random.randrange(values.size)
                    values.flat[at] = values.flat[at] + 1
                    f[name][...] = values
                what = f"{name}[{at}] changed"
            else:
                data = bytearray(original)
                for _ in range(self.random.choice([1, 8, 64])):
                    data[self.random.randrange(len(data))] ^= 1 << self.random.randrange(8)
                damaged.write_bytes(bytes(data))
                what = "flipped bits"
            args = ["run", "s.yaml", "--reuse", "earlier.h5", "-o", "out.h5", "--quiet",
                    "--threads", "2"]
            self.count("damaged_reuse")
            result = self.run(args, folder, timeout=60)
            if self.check("damaged_reuse", args + [f"({what})"], result, [damaged]):
                continue
            left = [p.name for p in folder.glob("out.h5.*")]
            if result.code != 0 and left:
                self.find("damaged_reuse", f"{what}: refused (exit {result.code}) but left {left}",
                          args, [damaged])
            elif result.code == 0:
                difference = self.same_results(folder / "out.h5", fixture / "results.h5")
                if difference:  # a damage that reads as intact must still give the true values
                    self.find("damaged_reuse", f"{what}: exit 0 but {difference}", args, [damaged])

    # ---- reuse of edited or retried files -----------------------------------------------
    def reuse_files(self) -> Path:
        """block_small with a step budget too small for 27 of its 48 jobs: a fresh run, the
        same file after a --retry-failed with a larger budget, and block_refine's file."""
        folder = self.work / "reuse"
        if folder.exists():
            return folder
        folder.mkdir()
        text = BLOCK_SMALL.read_text().replace("t_end: 20.0", "t_end: 20.0\n  max_steps: 2500")
        (folder / "tight.yaml").write_text(text)
        shutil.copy(BLOCK_SMALL.parent / "block_refine.yaml", folder / "refine.yaml")
        steps = [(["run", "tight.yaml", "-o", "fresh.h5"], 1),
                 (["run", "tight.yaml", "-o", "retried.h5"], 1),
                 (["run", "tight.yaml", "-o", "retried.h5", "--retry-failed", "--max-steps",
                   "1000000"], 0),
                 (["run", "refine.yaml", "-o", "refined.h5"], 0)]
        for args, expected in steps:
            result = self.run(args + ["--quiet", "--threads", "2"], folder, timeout=120)
            if result.code != expected:
                raise RuntimeError(f"making the reuse files failed ({args}): " + result.stderr)
        return folder

    def edit_for_reuse(self, folder: Path, trial: int) -> tuple[Path, str, str, Path]:
        """A copy of one of the reuse files with one edit its checks must see; returns it, what
        was edited, the study that reuses it, and the file a fresh run of that study gives."""
        kind = self.random.randrange(5)
        source = {0: "retried.h5", 1: "fresh.h5", 2: "fresh.h5", 3: "refined.h5",
                  4: "fresh.h5"}[kind]
        edited = folder / f"edited_{trial}.h5"
        shutil.copy(folder / source, edited)
        study, fresh = "tight.yaml", folder / "fresh.h5"
        with h5py.File(edited, "r+") as f:
            if kind == 0:
                what = "rows recomputed by --retry-failed --max-steps 1000000"
            elif kind in (1, 2):
                text = f.attrs["study_text"]
                text = text.decode() if isinstance(text, bytes) else text
                start = self.random.choice(["0.1", "0.3", "0.4", "0.5"])
                moved = text.replace("linspace: [0.2,", f"linspace: [{start},")
                f.attrs["study_text"] = moved
                what = f"study_text's linspace moved to start at {start}"
                if kind == 2:  # and study_sha256 made to match the edited text
                    (folder / f"moved_{trial}.yaml").write_text(moved)
                    result = self.run(["run", f"moved_{trial}.yaml", "-o", f"moved_{trial}.h5",
                                       "--quiet", "--threads", "2"], folder, timeout=120)
                    with h5py.File(folder / f"moved_{trial}.h5", "r") as moved_file:
                        f.attrs["study_sha256"] = moved_file.attrs["study_sha256"]
                    study = f"moved_{trial}.yaml"
                    fresh = folder / f"moved_{trial}.h5"
                    what += " and study_sha256 made to match it"
                    if result.code != 1:
                        raise RuntimeError("the moved study's run failed: " + result.stderr)
            elif kind == 3:
                xi = f["refined/xi"][()]
                i, j = self.random.sample(range(len(xi)), 2)
                xi[i], xi[j] = xi[j], xi[i]
                f["refined/xi"][...] = xi
                study, fresh = "refine.yaml", folder / "refined.h5"
                what = f"/refined/xi {i} and {j} swapped"
            else:
                name = self.random.choice(["rtol", "atol", "max_steps"])
                values = f[name][()]
                k = self.random.randrange(len(values))
                values[k] = values[k] * 10
                f[name][...] = values
                what = f"/{name} of job {k} changed"
        return edited, what, study, fresh

    def attack_reuse(self, trials: int) -> None:
        folder = self.reuse_files()
        for trial in range(trials):
            edited, what, study, fresh = self.edit_for_reuse(folder, trial)
            out = folder / f"reused_{trial}.h5"
            args = ["run", study, "--reuse", edited.name, "-o", out.name, "--quiet", "--threads",
                    "2"]
            self.count("reuse")
            result = self.run(args, folder, timeout=120)
            if self.check("reuse", args + [f"({what})"], result, [edited]):
                continue
            if result.code in (0, 1):
                difference = self.same_results(out, fresh)
                if difference:
                    self.find("reuse", f"{what}: --reuse exited {result.code} but {difference} "
                              "from a fresh run", args, [edited])
            elif not out.exists() and Path(f"{out}.journal").exists():
                self.find("reuse", f"{what}: refused, but left {out.name}.journal", args, [edited])

    # ---- one integrator across state sizes ----------------------------------------------
    def attack_integrator_reuse(self, trials: int) -> None:
        """ring_impact sweeps whose state size (4 N unknowns) changes from job to job in a random
        order, with every method and linear solver: each thread's integrator reinitialises or
        rebuilds its solver between sizes. One thread and two must give the same values."""
        methods = ["auto", "cvode_bdf", "cvode_adams", "arkode_erk", "arkode_dirk",
                   "odeint_dopri5"]
        for _ in range(trials):
            folder = self.fresh_dir("integrator_reuse")
            sizes = self.random.sample([4, 8, 12, 16, 20], self.random.randint(2, 4))
            method = self.random.choice(methods)
            solver = self.random.choice(["automatic", "dense", "sparse"])
            study = folder / "reuse.yaml"
            study.write_text(
                "study: integrator_reuse\nmodel: ring_impact\ndescription: sizes in turn\n"
                f"sweep:\n  kappa_a: [0.0, 10.0e-3]\n  N: {sizes}\n"
                f"integrator:\n  t_end: 0.05\n  method: {method}\n  linear_solver: {solver}\n"
                "output: out.h5\n")
            outputs = []
            for threads in ("1", "2"):
                args = ["run", "reuse.yaml", "-o", f"out{threads}.h5", "--threads", threads,
                        "--quiet"]
                self.count("integrator_reuse")
                result = self.run(args, folder)
                if self.check("integrator_reuse", args, result, [study]):
                    break
                if result.code not in (0, 1):  # 1: some jobs failed, the file is written
                    self.find("integrator_reuse",
                              f"exit {result.code}: " + result.stderr.strip()[:300], args, [study])
                    break
                outputs.append(folder / f"out{threads}.h5")
            if len(outputs) == 2:
                difference = self.same_results(*outputs)
                if difference:
                    self.find("integrator_reuse", f"1 thread and 2 differ: {difference}",
                              ["run", "reuse.yaml", "--threads", "1 / 2"], [study])

    # ---- signals and limits in every stage ----------------------------------------------
    def signal_reference(self, study: Path) -> Path:
        """The uninterrupted run's file of one of tests/data/studies."""
        folder = self.work / "signal_references"
        out = folder / f"{study.stem}.h5"
        if not out.exists():
            folder.mkdir(exist_ok=True)
            result = self.run(["run", str(study), "-o", str(out), "--threads", "2", "--quiet"],
                              folder, timeout=120)
            if result.code != 0:
                raise RuntimeError(f"the reference run of {study.name} failed: " + result.stderr)
        return out

    def signalled(self, command: list[str], folder: Path, after: Path, deliver,
                  stdout=subprocess.DEVNULL, preexec=None, env=None) -> Result:
        """Runs `command`, waits until `after` holds more than a header (the run has taken
        its lock: the stop guard is in place), sleeps a random moment, calls
        deliver(process) unless it already ended, and waits for the end."""
        start = time.monotonic()
        process = subprocess.Popen(command, cwd=folder, stdin=subprocess.DEVNULL, stdout=stdout,
                                   stderr=subprocess.PIPE if stdout == subprocess.DEVNULL
                                   else stdout, start_new_session=True, preexec_fn=preexec,
                                   env=env)
        if deliver is not None:
            deadline = time.monotonic() + HANG_SECONDS
            while process.poll() is None and time.monotonic() < deadline and not (
                    after.exists() and after.stat().st_size > (0 if after.suffix == ".lock"
                                                               else 4096)):
                time.sleep(0.005)
            time.sleep(self.random.uniform(0.0, 0.3))
            if process.poll() is None:
                deliver(process)
        try:
            _, err = process.communicate(timeout=60)
            code: int | None = process.returncode
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            _, err = process.communicate()
            code = None
        text = err.decode("utf-8", "replace") if err else ""
        return Result(code, time.monotonic() - start, text)

    @staticmethod
    def children(parent: int) -> dict[int, int]:
        """The pids of `parent`'s children by MPI rank (OMPI_COMM_WORLD_RANK)."""
        ranks: dict[int, int] = {}
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / "stat").read_text()
                if int(stat[stat.rindex(")") + 2:].split()[1]) != parent:
                    continue
                environ = (entry / "environ").read_bytes().split(b"\0")
            except (OSError, ValueError):
                continue
            for item in environ:
                if item.startswith(b"OMPI_COMM_WORLD_RANK="):
                    ranks[int(item.split(b"=")[1])] = int(entry.name)
        return ranks

    def attack_signals(self, trials: int) -> None:
        """SIGTERM and SIGINT in every stage (a fault point's or a random moment), closed pipes
        on stdout and stderr (SIGPIPE), a file-size limit (SIGXFSZ, `ulimit -f`), and, when
        mpirun exists, signals to mpirun or to its ranks: the run ends as finished (0) or
        interrupted (5; Open MPI's signalled mpirun: 1), or at the limit as a full disk (3),
        never by the signal, with no lock or partial file left, and --resume gives the file
        of an uninterrupted run."""
        studies = ROOT / "tests/data/studies"
        stages = [("box_calibrate", "while_calibrating"), ("block_small", "after_records"),
                  ("block_refine", "after_records"), ("block_small", "while_writing"),
                  ("block_refine", "while_searching"), ("block_refine", "before_rename")]
        mpirun = shutil.which("mpirun")
        kinds = ["stage", "moment", "pipe", "limit", "mpi" if mpirun else "moment"]
        for trial in range(trials):
            kind = kinds[trial % len(kinds)]
            folder = self.fresh_dir("signals")
            out = folder / "out.h5"
            name, point = self.random.choice(stages)
            study = studies / f"{name}.yaml"
            if kind == "mpi":
                study = self.slow_study(folder)
            args = ["run", str(study), "-o", str(out), "--threads", "2", "--grace", "0.5"]
            command = [str(self.binary), *args]
            env, stdout, preexec, deliver = None, subprocess.DEVNULL, None, None
            sig = self.random.choice([signal.SIGTERM, signal.SIGINT])
            expected = {0, 5}
            if kind == "stage":
                env = dict(os.environ, ODDSWEEP_FAULT=point, ODDSWEEP_FAULT_SIGNAL=sig.name[3:])
                if point == "after_records":
                    env["ODDSWEEP_FAULT"] += f":{self.random.randrange(0, 40)}"
                what = f"{sig.name} at {env['ODDSWEEP_FAULT']}"
            elif kind == "moment":
                deliver = lambda p, s=sig: p.send_signal(s)  # noqa: E731
                what = f"{sig.name} at a random moment"
            elif kind == "pipe":
                read, stdout = os.pipe()
                os.close(read)  # the reader is gone before the first line
                args.append("--progress")
                command.append("--progress")
                expected = {0}
                what = "stdout and stderr into a closed pipe"
            elif kind == "limit":
                limit = self.random.randint(1024, 200 * 1024)
                preexec = lambda n=limit: resource.setrlimit(  # noqa: E731
                    resource.RLIMIT_FSIZE, (n, n))
                expected = {0, 3}
                what = f"a file-size limit of {limit} bytes"
            else:
                command = [mpirun, "--oversubscribe", "--allow-run-as-root", "-n", "2",
                           *command[:-4], "--threads", "1", "--grace", "0.5"]
                target = self.random.choice(["mpirun", "ranks", "rank 1"])
                expected = {0, 1} if target == "mpirun" else {0, 5}

                def deliver(p, target=target, s=sig):
                    if target == "mpirun":
                        p.send_signal(s)
                        return
                    for rank, pid in self.children(p.pid).items():
                        if target == "ranks" or rank == 1:
                            os.kill(pid, s)
                what = f"{sig.name} to {target} under mpirun -n 2"
            self.count("signals")
            after = out.with_name("out.h5.journal" if kind == "mpi" else "out.h5.lock")
            result = self.signalled(command, folder, after, deliver, stdout, preexec, env)
            if stdout != subprocess.DEVNULL:
                os.close(stdout)
            inputs = [study] if study.parent == folder else []
            if self.check("signals", args, result, inputs):
                continue
            journal = out.with_name("out.h5.journal")
            problems = []
            if result.code not in expected:
                problems.append(f"exit {result.code}, expected one of {sorted(expected)}")
            for left in ("out.h5.lock", "out.h5.partial"):
                if (folder / left).exists():
                    problems.append(f"{left} left behind")
            if journal.exists() and result.code in (1, 5) and "interrupted; " not in result.stderr:
                problems.append("no word of the interruption")
            if result.code == 3 and "is intact and holds every" not in result.stderr:
                problems.append("no word of the journal at the limit")
            if journal.exists():
                resumed = self.run(["run", str(study), "-o", str(out), "--threads", "2",
                                    "--quiet", "--resume"], folder, timeout=120)
                if resumed.code != 0:
                    problems.append(f"--resume failed (exit {resumed.code}): "
                                    + resumed.stderr.strip()[:300])
            if not problems:
                reference = self.reference() if kind == "mpi" else self.signal_reference(study)
                difference = self.same_results(out, reference)
                if difference:
                    problems.append(difference)
            if problems:
                self.find("signals", f"{what}: " + "; ".join(problems) + " ("
                          + result.stderr.strip()[-300:] + ")", args, inputs)

    # ---- thresholds ---------------------------------------------------------------------
    def attack_thresholds(self, trials: int) -> None:
        """Threshold blocks with a random bracket, scan, xtol and evaluation budget on the odd
        block's growth rate (its Hopf points kappa_a* = +-Gamma sqrt(kappa / I) known in closed
        form), run for real. A point found lies in its final bracket, at most xtol wide, and
        the bracket holds a crossing; a point not found stores NaN for what it lacks, is named
        on stderr, and the run exits 6."""
        root_kappa_over_i = (0.048 / 0.001125) ** 0.5  # the odd block's defaults
        folder = self.fresh_dir("thresholds")
        for _ in range(trials):
            gammas = sorted(self.random.sample([0.001, 0.002, 0.0028, 0.004, 0.006],
                                               self.random.randint(1, 3)))
            crossings = [s * g * root_kappa_over_i for g in gammas for s in (-1, 1)]
            centre = self.random.choice(crossings + [0.0, 0.05])
            lower = centre - self.random.uniform(0.0, 0.03)
            upper = max(centre + self.random.uniform(0.0, 0.03), lower + 1e-6)
            xtol = 10.0 ** self.random.uniform(-14, -2)
            scan = self.random.randint(2, 30)
            budget = self.random.randint(1, 60)
            sweep = f"sweep:\n  Gamma: {gammas}\n" if len(gammas) > 1 else ""
            fixed = "" if sweep else f"parameters: {{Gamma: {gammas[0]}}}\n"
            study = folder / f"threshold_{self._counter}.yaml"
            self._counter += 1
            study.write_text(
                f"study: thresholds\nmodel: odd_block\n{fixed}{sweep}integrator: {{t_end: 0.5}}\n"
                f"threshold: {{parameter: kappa_a, bracket: [{lower!r}, {upper!r}], "
                f"xtol: {xtol!r}, scan_points: {scan}, max_evaluations: {budget}}}\n")
            out = folder / "out.h5"
            out.unlink(missing_ok=True)
            args = ["run", study.name, "-o", out.name, "--quiet"]
            self.count("thresholds")
            result = self.run(args, folder)
            if self.check("thresholds", args, result, [study]):
                continue
            if result.code not in (0, 6) or not out.exists():
                self.find("thresholds", f"exit {result.code}: {result.stderr.strip()[-300:]}",
                          args, [study])
                continue
            problems = self.threshold_problems(out, gammas, crossings, xtol, result)
            if problems:
                self.find("thresholds", "; ".join(problems[:3]), args, [study])

    @staticmethod
    def threshold_problems(out: Path, gammas: list[float], crossings: list[float], xtol: float,
                           result: Result) -> list[str]:
        with h5py.File(out, "r") as f:
            t = f["threshold"]
            column = {name: t[name][...].ravel() for name in
                      ("value", "criterion", "bracket_lower", "bracket_upper", "frequency",
                       "period", "crossing_speed", "found", "evaluations")}
            messages = [m.decode() if isinstance(m, bytes) else m
                        for m in t["message"][...].ravel()]
            budget = int(t.attrs["max_evaluations"])
        problems = []
        missed = 0
        for i, found in enumerate(column["found"]):
            value, low, high = (column[k][i] for k in ("value", "bracket_lower", "bracket_upper"))
            where = f"Gamma = {gammas[i]!r}" if len(gammas) > 1 else "the threshold point"
            if column["evaluations"][i] > budget:
                problems.append(f"{where}: {column['evaluations'][i]} evaluations > {budget}")
            if found:
                if not low <= value <= high:
                    problems.append(f"{where}: found {value!r} outside its bracket "
                                    f"[{low!r}, {high!r}]")
                if high - low > xtol and "adjacent doubles" not in messages[i]:
                    problems.append(f"{where}: found with a bracket {high - low!r} wide > "
                                    f"xtol {xtol!r}")
                # the bracket holds a crossing (up to the eigenvalues' rounding)
                near = min(abs(c - value) for c in crossings)
                if near > (high - low) + 1e-12:
                    problems.append(f"{where}: {value!r} is {near!r} from every crossing")
                continue
            missed += 1
            for name in ("value", "criterion", "frequency", "period", "crossing_speed"):
                if not np.isnan(column[name][i]):
                    problems.append(f"{where}: not found but {name} = {column[name][i]!r}, not NaN")
            if "no sign change" in messages[i] and not (np.isnan(low) and np.isnan(high)):
                problems.append(f"{where}: no bracket but bracket_lower/upper = {low!r}, {high!r}")
            if len(gammas) > 1 and missed <= 10 and f"{where}: " not in result.stderr:
                problems.append(f"{where}: not found, and stderr does not name it")
        if (missed > 0) != (result.code == 6):
            problems.append(f"exit {result.code} with {missed} point(s) not found")
        return problems

    # ---- limits -------------------------------------------------------------------------
    def limits_study(self, base: str) -> tuple[str, str, bool]:
        """A study beyond a limit: (what, text, whether it must be refused)."""
        huge = self.random.choice(["10000001", "4294967298", "9007199254740992",
                                   "9223372036854775807", "18446744073709551616", "1e30"])
        axis = "  xi: {linspace: [0.2, 1.6, 48]}\n"
        kind = self.random.randrange(7)
        if kind == 0:  # one axis too long, or two whose product is beyond the job limit
            n = self.random.choice([huge, "10000000 "])
            extra = "" if n == huge else "  kappa: {linspace: [0.04, 0.05, 10000000]}\n"
            return f"linspace n = {n.strip()}", base.replace(
                axis, f"  xi: {{linspace: [0.2, 1.6, {n.strip()}]}}\n" + extra), True
        if kind == 1:
            value = self.random.choice([huge, "0", "-1", "2.5", "9007199254740991"])
            text = base.replace("  t_end: 20.0\n", f"  t_end: 20.0\n  max_steps: {value}\n")
            return f"max_steps {value}", text, value != "9007199254740991"
        if kind == 2:
            return f"refine.max_jobs {huge}", base + (
                f"refine: {{observable: regime, depth: 2, max_jobs: {huge}}}\n"), True
        if kind in (3, 4):
            key = "sample_dt" if kind == 3 else "record_dt"
            dt = self.random.choice(["1.0e-300", "1.0e-12", "1.0e-9", "5.0e-7", "1.0e-320"])
            text = base.replace("  t_end: 20.0\n", f"  t_end: 20.0\n  {key}: {dt}\n")
            return f"{key} {dt}", text, True
        if kind == 5:
            value = self.random.choice([huge, "-1"])
            text = base.replace("jobs: [5, 40]", f"jobs: [5, {value}]")
            return f"record.jobs [{value}]", text, True
        # A derived expression of 4 KB and more, which parses or fails at its end.
        terms = " + 0 * xi" * self.random.choice([500, 2000])
        tail = self.random.choice(["", " + Gama", " + (xi"])
        expression = f"xi * Gamma * sqrt(kappa / I){terms}{tail}"
        text = base.replace('"xi * Gamma * sqrt(kappa / I)"', f'"{expression}"')
        what = f"a derived expression of {len(expression)} characters ending {tail!r}"
        return what, text, tail != ""

    def attack_limits(self, trials: int) -> None:
        folder = self.fresh_dir("limits")
        base = BLOCK_SMALL.read_text()
        (folder / "s.yaml").write_text(base)
        fifo = folder / "fifo"
        os.mkfifo(fifo)
        location = re.compile(r"[^\s:]+\.yaml:\d+:\d+: ")
        gib = 1 << 30

        def limited(stack: int | None = None):
            def apply() -> None:
                resource.setrlimit(resource.RLIMIT_AS, (2 * gib, 2 * gib))
                if stack:
                    resource.setrlimit(resource.RLIMIT_STACK, (stack, stack))
            return apply

        counts = ["1025", "100000", "4294967298", "99999999999", "9223372036854775807",
                  "18446744073709551616", "1e30", "-1", "0"]
        for trial in range(trials):
            out = f"out_{trial}.h5"
            env = dict(os.environ)
            stack = None
            must_refuse = True
            study_at_fault = False
            reason = ""
            kind = self.random.randrange(5)
            if kind == 0:
                count = self.random.choice(counts)
                source = self.random.choice(["--threads", "OMP_NUM_THREADS", "SLURM_CPUS_PER_TASK"])
                args = ["run", "s.yaml", "-o", out, "--quiet"]
                if source == "--threads":
                    args += ["--threads", count]
                else:
                    env[source] = count
                    # Not a positive integer: OpenMP and oddsweep leave such a value unused.
                    must_refuse = count not in ("-1", "0", "1e30")
                what = f"{source} {count}"
            elif kind == 1:  # a team whose stacks the address space cannot hold
                stack = gib
                threads = self.random.choice([3, 4, 8])
                args = ["run", "s.yaml", "-o", out, "--quiet", "--threads", str(threads)]
                what = f"--threads {threads} with 1 GiB stacks in 2 GiB"
            elif kind == 2:
                n = self.random.choice(["49", "4294967298", "4294967296", "99999999999",
                                        "18446744073709551616", "48"])
                i = str(self.random.randrange(min(int(n), 2**63)))
                if self.random.random() < 0.5:
                    args = ["run", "s.yaml", "-o", out, "--quiet", "--shard", f"{i}/{n}"]
                else:
                    args = ["run", "s.yaml", "-o", out, "--quiet"]
                    env.update(SLURM_ARRAY_TASK_ID=i, SLURM_ARRAY_TASK_MIN="0",
                               SLURM_ARRAY_TASK_COUNT=n)
                must_refuse = n != "48"
                what = f"shard {i}/{n}"
            elif kind == 3:
                target = self.random.choice(["/dev/zero", str(fifo), str(folder), "/dev/null"])
                args = ["run", "s.yaml", "-o", out, "--quiet", "--reuse", target]
                what = f"--reuse {target}"
                reason = "" if target == str(folder) else "not a regular file"
            else:
                what, text, must_refuse = self.limits_study(base)
                study = folder / f"limits_{trial}.yaml"
                study.write_text(text)
                args = ["run", study.name, "-o", out, "--quiet"]
                study_at_fault = True
                reason = ("unknown symbol 'Gama'" if "Gama" in what else
                          "does not parse" if "(xi" in what else "")
            for command in ([["validate", args[1]], ["run", args[1], "--dry-run"]]
                            if study_at_fault else []) + [args]:
                self.count("limits")
                result = self.run(command, folder, timeout=30, env=env,
                                  preexec_fn=limited(stack))
                shown = command + [f"({what})"]
                if self.check("limits", shown, result, [folder / command[1]]):
                    continue
                if must_refuse and result.code not in (2, 3):
                    self.find("limits", f"{what}: exit {result.code}, not refused: "
                              + result.stderr.strip()[:200], shown, [folder / command[1]])
                if result.code == 2 and study_at_fault and not location.search(result.stderr):
                    self.find("limits", f"{what}: refused without file:line:col: "
                              + result.stderr.strip()[:300], shown, [folder / command[1]])
                if result.code in (2, 3) and reason and reason not in result.stderr:
                    self.find("limits", f"{what}: the message lost its reason ({reason!r}): "
                              + result.stderr.strip()[-300:], shown, [folder / command[1]])
                left = [p.name for p in folder.glob(out + ".*")]
                if left:
                    self.find("limits", f"{what}: exit {result.code} left {', '.join(left)}",
                              shown, [folder / command[1]])
                    for path in folder.glob(out + ".*"):
                        path.unlink()


ATTACKS = {"studies": 20, "outputs": 2, "kills": 1, "journals": 1, "shards": 4, "slurm": 4,
           "reuse": 3, "integrator_reuse": 1, "signals": 5, "writers": 2, "damaged_reuse": 3,
           "thresholds": 5, "limits": 6}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=10, help="scale of every attack (default 10)")
    parser.add_argument("--seed", type=int, default=20261216)
    parser.add_argument("--only", nargs="+", choices=sorted(ATTACKS), help="attacks to run")
    parser.add_argument("--binary", type=Path,
                        default=Path(os.environ.get("ODDSWEEP_BINARY", ROOT / "build/oddsweep")))
    parser.add_argument("--work", type=Path, help="working folder (default: a new temporary one)")
    args = parser.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="oddsweep_attack_"))
    attacker = Attacker(args.binary.resolve(), work, args.seed)
    for name in args.only or ATTACKS:
        start = time.monotonic()
        before = len(attacker.findings)
        getattr(attacker, f"attack_{name}")(ATTACKS[name] * args.trials)
        print(f"{name:9s} {attacker.tried.get(name, 0):6d} inputs  "
              f"{len(attacker.findings) - before:3d} findings  {time.monotonic() - start:7.1f} s",
              flush=True)
    for finding in attacker.findings:
        print(f"FINDING [{finding.attack}] {finding.what}\n"
              f"  oddsweep {' '.join(map(repr, finding.command))}"
              + "".join(f"\n  input: {path}" for path in finding.kept))
    print(f"working folder: {work}")
    return 1 if attacker.findings else 0


if __name__ == "__main__":
    sys.exit(main())
