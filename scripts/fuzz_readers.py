"""Fuzz every reader a user's file reaches with damaged copies of the bundled files.

    python scripts/fuzz_readers.py 10000 [--seed S] [--reader osim] [--only INDEX]

Each case (tests/support/fuzzing.py: a bundled .osim, .vtp mesh, model .json, trial .mot/.sto/.csv, GRF
.mot, OpenCap session folder or .zip, lesson .yaml/.json, OpenSim force file .sto, with flipped bytes, truncation, deleted and
duplicated spans, extreme numbers, dropped elements and lines, junk) is fed to its reader as the GUI would
(a model is also evaluated, a trial evaluated at every frame, a lesson's captions filled) in a worker
process that runs the cases one after another, with a memory cap and a temporary folder of its own that
must be empty after every case (a session zip's extraction removed): a case that takes longer than
--timeout is a hang (the worker is killed and a new one takes the next case). Prints read / refused
(InputError/ModelError in one line naming the file) / other (anything else, a warning included) / hang,
the slowest case, and each other or hang, whose files are saved under --save for reproduction
(`--only INDEX` with the same --seed runs that case again). Exit status 1 if any case is other or hang.
"""

from __future__ import annotations

import argparse
import multiprocessing
import resource
import shutil
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.support import fuzzing  # noqa: E402


def _worker(conn, base_seed: int, reader: str | None, work: str, save: str, memory_mb: int) -> None:
    """Runs the cases sent by index until told to stop; answers each with its outcome."""
    resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))
    seeds = [s for s in fuzzing.seeds() if reader is None or s.reader == reader]
    cache: dict = {}
    folder = Path(work) / "current"
    tmp = Path(work) / "tmp"  # the readers' own temporary folders (a session zip's): each must be gone after its case
    shutil.rmtree(tmp, ignore_errors=True)  # what a killed worker's case left
    tmp.mkdir()
    tempfile.tempdir = str(tmp)
    while True:
        index = conn.recv()
        if index is None:
            return
        case = fuzzing.make_case(seeds, index, base_seed, cache)
        conn.send(("start", case.seed.name, case.seed.reader, case.mutations))
        t0 = time.perf_counter()
        out = fuzzing.run(case, folder)
        seconds = time.perf_counter() - t0
        left = sorted(p.name for p in tmp.iterdir())
        if left:
            out = fuzzing.Outcome("other", f"left in the temporary folder: {', '.join(left[:3])} (after {out.kind}: {out.message[:100]})")
            shutil.rmtree(tmp)
            tmp.mkdir()
        if out.kind == "other":
            _save(folder, Path(save) / f"{index}-{case.seed.reader}", case, out.message, out.detail)
        conn.send(("done", out.kind, out.message, seconds))


def _save(folder: Path, dest: Path, case, message: str, detail: str) -> None:
    """The case's files and what happened, for reproduction."""
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(folder, dest) if folder.exists() else dest.mkdir(parents=True)
    (dest / "CASE.txt").write_text(f"case {case.index}: {case.seed.reader} {case.seed.name} "
                                   f"mutations {', '.join(case.mutations)}\n{message}\n\n{detail}\n")


class Pool:
    """One worker process (forked from this one, the explorer already imported and warm), replaced when
    a case hangs."""

    def __init__(self, args, work: Path):
        self.args, self.work = args, work
        self.ctx = multiprocessing.get_context("fork")
        self.proc = None
        self.start()

    def start(self):
        self.conn, child = self.ctx.Pipe()
        a = self.args
        self.proc = self.ctx.Process(target=_worker, args=(child, a.seed, a.reader, str(self.work), str(a.save), a.memory_mb),
                                     daemon=True)
        self.proc.start()
        child.close()

    def case(self, index: int):
        """(seed name, reader, mutations, kind, message, seconds) of case `index`; kind "hang" past --timeout."""
        self.conn.send(index)
        started = self._recv(self.args.timeout + 60)  # writing the case: never slow, but the machine may be
        if started is None:
            return ("?", "?", (), "hang", "the worker did not start the case", self.args.timeout)
        if started[0] == "done":  # the worker died writing the case
            return ("?", "?", (), *started[1:])
        _, name, reader, mutations = started
        done = self._recv(self.args.timeout)
        if done is None:
            self.proc.kill()
            self.proc.join()
            _save_hang(self.work / "current", self.args.save / f"{index}-{reader}", index, name, mutations, self.args.timeout)
            self.start()
            return (name, reader, mutations, "hang", f"no answer within {self.args.timeout:g} s", self.args.timeout)
        _, kind, message, seconds = done
        return (name, reader, mutations, kind, message, seconds)

    def _recv(self, seconds: float):
        try:
            return self.conn.recv() if self.conn.poll(seconds) else None
        except (EOFError, OSError):  # the worker died (a crash in C code)
            self.proc.join()
            code = self.proc.exitcode
            self.start()
            return ("done", "other", f"the worker died (exit code {code})", 0.0)

    def close(self):
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.proc.join(5)
        if self.proc.is_alive():
            self.proc.kill()


def _save_hang(folder: Path, dest: Path, index: int, name: str, mutations, seconds: float) -> None:
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(folder, dest) if folder.exists() else dest.mkdir(parents=True)
    (dest / "CASE.txt").write_text(f"case {index}: {name} mutations {', '.join(mutations)}\nhang: no answer within {seconds:g} s\n")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("n", type=int, help="number of cases")
    p.add_argument("--seed", type=int, default=0, help="the run's random seed (a case is fixed by seed and index)")
    p.add_argument("--reader", choices=sorted(fuzzing.READERS), help="only the seeds of this reader")
    p.add_argument("--only", type=int, help="run only case INDEX (reproduce one)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds before a case is a hang (default 10)")
    p.add_argument("--limit", type=float, default=2.0, help="seconds a case may take (default 2): slower ones are listed")
    p.add_argument("--memory-mb", type=int, default=4096, help="the worker's address-space cap (default 4096)")
    p.add_argument("--save", type=Path, default=Path(tempfile.gettempdir()) / "fuzz_readers",
                   help="folder for the files of each other/hang case")
    args = p.parse_args(argv)
    args.save.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    import explorer.dynamics.warm  # noqa: F401 - the compiled loops ready before the worker forks
    for name in ("gait2354", "LaiUhlrich2022"):
        fuzzing.bundled(name)
    print(f"warm in {time.perf_counter() - t0:.1f} s; seed {args.seed}", flush=True)

    indices = [args.only] if args.only is not None else range(args.n)
    counts, by_reader, bad, slow = Counter(), Counter(), [], []
    slowest = (0.0, None)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fuzz_readers_") as work:
        pool = Pool(args, Path(work))
        try:
            for k, i in enumerate(indices, 1):
                name, reader, mutations, kind, message, seconds = pool.case(i)
                counts[kind] += 1
                by_reader[(reader, kind)] += 1
                line = f"case {i}: {reader} {name} [{', '.join(mutations)}] {seconds:.2f} s: {kind}: {message}"
                if kind in ("other", "hang"):
                    bad.append(line)
                    print(line, flush=True)
                elif args.only is not None:
                    print(line)
                if seconds > args.limit:
                    slow.append(line)
                if seconds > slowest[0]:
                    slowest = (seconds, line)
                if k % 500 == 0:
                    print(f"  {k} cases, {time.perf_counter() - t0:.0f} s: {dict(counts)}", flush=True)
        finally:
            pool.close()
    total = time.perf_counter() - t0

    n = sum(counts.values())
    print(f"\n{n} cases in {total:.0f} s ({1000 * total / max(n, 1):.0f} ms each): read {counts['read']}, "
          f"refused {counts['refused']}, other {counts['other']}, hang {counts['hang']}")
    for reader in sorted({r for r, _ in by_reader}):
        print(f"  {reader:20s}" + "  ".join(f"{k} {by_reader[(reader, k)]}" for k in ("read", "refused", "other", "hang")))
    print(f"slowest: {slowest[1]}")
    print(f"over {args.limit:g} s: {len(slow)}")
    for line in slow[:10]:
        print("  " + line)
    if bad:
        print(f"other/hang cases saved under {args.save}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
