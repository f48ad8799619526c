"""scripts/bench_suite.py: the kinds of process it tells apart, and the CPU it reads from /proc."""

import importlib.util
import subprocess
import sys
import time

import pytest

from tests.support import ROOT

spec = importlib.util.spec_from_file_location("bench_suite", ROOT / "scripts" / "bench_suite.py")
bench_suite = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench_suite)


@pytest.mark.parametrize("cmdline, kind", [
    ("/usr/lib/chromium/chromium --type=gpu-process --use-angle=swiftshader", "Chromium GPU process"),
    ("/usr/lib/chromium/chromium --type=renderer --lang=en-US", "Chromium renderer"),
    ("/usr/lib/chromium/chromium --headless --remote-debugging-pipe", "Chromium, the rest"),
    ("/venv/lib/python3.11/site-packages/playwright/driver/node run-driver", "Playwright driver"),
    ("/venv/bin/python /work/launch.py --port 4000 --exports x", "explorer servers"),
    ("/venv/bin/explorer serve --port 4000", "explorer servers"),
    ("/venv/bin/python -B -c from multiprocessing.forkserver import main; main(3, 4)",
     "upload readers and other multiprocessing children"),
    ("/venv/bin/python -m pytest -q -n 2", "pytest"),
    ("/venv/bin/python -m explorer grid --out g.csv", "explorer CLI"),
    ("git clone -q a b", "other"),
])
def test_each_kind_of_process(cmdline, kind):
    assert bench_suite.kind(cmdline) == kind


def test_the_cpu_of_a_child_and_its_grandchild_is_counted():
    """A child that spins 0.6 s of CPU and starts a grandchild that does the same: both are read, as "other".
    Each sleeps 0.6 s after spinning, so that a sample (every 0.25 s) sees its last CPU before it ends."""
    spin = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.6: pass\ntime.sleep(0.6)\n"
    code = f"import subprocess, sys\nsubprocess.run([sys.executable, '-c', {spin!r}])\n{spin}"
    p = subprocess.Popen([sys.executable, "-c", code])
    sampler = bench_suite.Sampler(p.pid)
    sampler.start()
    p.wait(30)
    time.sleep(0.3)
    sampler.stop()
    assert 1.15 < sampler.cpu["other"] < 3.0, dict(sampler.cpu)
