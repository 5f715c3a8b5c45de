"""A stage's rule log tells the whole story (railvib.stage.setup_logging, issue 24 item 8):
its log records, the warnings the library raises (a TruncationWarning of modal.fix), and
the traceback of an uncaught exception, in the script and in a thread.

One test runs a stage through Snakemake (a one-rule workflow whose script calls the
library), one runs the same in a plain interpreter; both in subprocesses, so that the
hooks setup_logging installs never touch pytest's own.
"""
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# The stage: fixes a free chain at f_max above its band (modal.fix warns), logs, then
# fails in a worker thread and in the script.
STAGE = textwrap.dedent("""
    import sys
    import threading

    import numpy as np

    sys.path.insert(0, {tests!r})
    import assembled as A
    from railvib import modal
    from railvib.stage import setup_logging

    log = setup_logging({log})
    log.info("stage started")
    K, M = A.chain(np.ones(6), np.full(5, 1.0e3))
    ms = A.modal_set(K, M)
    C = np.zeros((1, 6))
    C[0, 0] = 1.0
    fixed = modal.fix(ms, C, float(ms.freq_hz.max()))
    log.info("fixed chain: %d modes", fixed.n_modes)
    t = threading.Thread(target=lambda: 1 / 0, name="worker-1")
    t.start()
    t.join()
    raise ValueError("the stage failed on purpose")
""")


def _check_log(text):
    assert "railvib: stage started" in text
    assert "fixed chain:" in text
    # the library's warning, with its category and where it was raised
    assert "TruncationWarning: fix: highest retained input mode" in text, text
    # the uncaught exceptions with their tracebacks
    assert "uncaught ZeroDivisionError in thread worker-1" in text, text
    assert "uncaught ValueError: the stage failed" in text, text
    assert text.count("Traceback (most recent call last)") == 2, text
    assert "ValueError: the stage failed on purpose" in text


def test_plain_interpreter_stage_log(tmp_path):
    log = tmp_path / "stage.log"
    script = tmp_path / "stage.py"
    script.write_text(STAGE.format(tests=str(REPO / "tests"), log=repr(str(log))))
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin",
                                           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    assert res.returncode == 1, res.stderr
    _check_log(log.read_text())
    # the traceback still reaches stderr; the warning went to the log only
    assert "ValueError: the stage failed on purpose" in res.stderr
    assert "TruncationWarning" not in res.stderr


@pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")
def test_snakemake_stage_log(tmp_path):
    (tmp_path / "stage.py").write_text(STAGE.format(tests=str(REPO / "tests"), log="snakemake.log[0]"))
    (tmp_path / "Snakefile").write_text(textwrap.dedent("""
        rule stage:
            output:
                "out.txt",
            log:
                "logs/stage.log",
            script:
                "stage.py"
    """))
    res = subprocess.run([sys.executable, "-m", "snakemake", "-c1", "out.txt"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin",
                                                      "HOME": str(tmp_path)})
    assert res.returncode != 0, res.stdout[-2000:]
    assert "Error in rule stage" in res.stdout + res.stderr
    _check_log((tmp_path / "logs" / "stage.log").read_text())
