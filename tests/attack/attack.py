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
                text = text[:at] + chr(ord(text[at]) ^ (1 << self.random.randrange(7))) + text[at + 1:]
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
        seeds = sorted((copy / "configs").glob("*.yaml")) + sorted((copy / "tests/data").rglob("*.yaml"))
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
                    self.find("studies", "rejected without file:line:col: " + result.stderr.strip()[:300],
                              args, [mutated])
                if len(result.stderr) > 20000:
                    self.find("studies", f"a {len(result.stderr)}-character message", args, [mutated])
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
            if victim.is_symlink() or not victim.is_file() or victim.read_text() != "the user's notes\n":
                self.find("outputs", f"wrote through to a file it was not named (output: {output_value}, "
                          f"link at {link_at})", args, [study])

    # ---- kill -9 and resume -------------------------------------------------------------
    def slow_study(self, folder: Path) -> Path:
        study = folder / "slow.yaml"
        text = BLOCK_SMALL.read_text().replace("48]", "160]").replace("t_end: 20.0", "t_end: 150.0")
        study.write_text(re.sub(r"output: .*", "output: out.h5", text))
        return study

    def reference(self) -> Path:
        folder = self.work / "reference"
        out = folder / "out.h5"
        if not out.exists():
            folder.mkdir(exist_ok=True)
            self.slow_study(folder)
            result = self.run(["run", "slow.yaml", "--threads", "2", "--quiet"], folder, timeout=600)
            if result.code != 0:
                raise RuntimeError("the reference run failed: " + result.stderr)
        return out

    def killed_run(self, folder: Path) -> float:
        """Starts the slow study and kills it with SIGKILL at a random moment; seconds run."""
        self.slow_study(folder)
        delay = self.random.uniform(0.05, 1.5)
        process = subprocess.Popen([str(self.binary), "run", "slow.yaml", "--threads", "2", "--quiet"],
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
                self.find("kills", f"resume after a kill at {delay:.2f} s failed (exit {result.code}): "
                          + result.stderr.strip()[:300], args, [])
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
            first_frame = data.find(b"ORow")  # a frame's magic (engine/run/journal.cpp): the header ends
            damaged, what, hit_records = self.damage(data, first_frame if first_frame > 0 else len(data))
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
                    self.find("journals", f"{what}: resumed file differs: {difference}", args, [kept])
                match = re.search(r"\((\d+) already done\)", result.stderr)
                already = int(match.group(1)) if match else -1
                reported = "journal" in result.stderr and ("dropped" in result.stderr or "damaged" in result.stderr)
                if hit_records and done_before >= 0 and already < done_before - 1 and not reported:
                    self.find("journals", f"{what}: {done_before - already} of {done_before} finished jobs "
                              "dropped without a word", args, [kept])
            elif result.code not in (2, 3):
                self.find("journals", f"{what}: resume exited {result.code}: {result.stderr.strip()[:200]}",
                          args, [kept])

    # ---- damaged shards -----------------------------------------------------------------
    def attack_shards(self, trials: int) -> None:
        folder = self.work / "shards"
        if not folder.exists():
            folder.mkdir()
            shutil.copy(BLOCK_SMALL, folder / "s.yaml")
            for args in (["run", "s.yaml", "-o", "whole.h5"], ["run", "s.yaml", "-o", "s0.h5", "--shard", "0/2"],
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
                data[at:at + 8] = self.random.choice([b"\xff" * 8, b"\x00" * 7 + b"\x01", b"\x7f" + b"\xff" * 7])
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
            if not self.check("shards", args + [f"({what})"], result, [damaged]) and result.code == 0:
                difference = self.same_results(merged, folder / "whole.h5")
                if difference:
                    self.find("shards", f"{what}: merge exited 0 but {difference}", args, [damaged])
            damaged.unlink()

    # ---- slurm --------------------------------------------------------------------------
    def attack_slurm(self, trials: int) -> None:
        folder = self.fresh_dir("slurm")
        shutil.copy(BLOCK_SMALL, folder / "s.yaml")
        payloads = ["p\ntouch PWNED", "p\rtouch PWNED", "p;touch PWNED", "$(touch PWNED)", "`touch PWNED`",
                    "p' ; touch PWNED; '", 'p" ; touch PWNED; "', "p\x00x", "\u2028touch PWNED", "-x" * 3000,
                    "--wrap=touch PWNED", "p #", "../../../../tmp/PWNED"]
        options = ["--time", "--merge-time", "--partition", "--account", "--mem", "--qos", "--constraint",
                   "--sbatch-line", "--dir", "-o"]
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
                if any(line.strip() == "touch PWNED" or line.startswith("touch PWNED") for line in lines):
                    self.find("slurm", f"{option} {payload!r} put a command into {script.name}", args, [script])
            if list(Path("/tmp").glob("PWNED*")) or (folder / "PWNED").exists():
                self.find("slurm", f"{option} {payload!r} wrote outside --dir", args, [])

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
           "limits": 6}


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
        print(f"FINDING [{finding.attack}] {finding.what}\n  oddsweep {' '.join(map(repr, finding.command))}"
              + "".join(f"\n  input: {path}" for path in finding.kept))
    print(f"working folder: {work}")
    return 1 if attacker.findings else 0


if __name__ == "__main__":
    sys.exit(main())
