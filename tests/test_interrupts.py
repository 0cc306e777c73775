"""Ctrl-C is never a user's bad input: "interrupted", exit 130, even when the KeyboardInterrupt
was swallowed on its way (torch inside safetensors, while a shipped checkpoint loads, raised
"could not determine the shape of object type 'torch.storage.UntypedStorage'" in its place, which
read as a corrupt checkpoint, exit 2), and when another error is raised while it is handled."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from prism_plan.errors import UserError, user_errors

ROOT = Path(__file__).resolve().parent.parent

#: Each trial forks a process that loads a shipped GAN checkpoint in a loop under the command line's error
#: policy; a real SIGINT reaches it at a random moment.  One JSON line: [exit status, last stderr line].
TRIALS = textwrap.dedent('''
    import json, os, random, select, signal, sys, tempfile, time

    import click

    from prism_plan.errors import user_errors
    from worldmodels.gan.checkpoints import SHIPPED_DIR, generator_path, read_tensors

    GAN = generator_path(SHIPPED_DIR, 1)

    @click.command()
    @user_errors
    def load():
        os.write(1, b"L")
        while True:
            read_tensors(GAN)

    trials, rng, results = int(sys.argv[1]), random.Random(int(sys.argv[2])), []
    for _ in range(trials):
        ready_r, ready_w = os.pipe()
        err = tempfile.TemporaryFile()
        pid = os.fork()
        if pid == 0:
            os.dup2(ready_w, 1)
            os.dup2(err.fileno(), 2)
            try:
                load.main(args=[], prog_name="load", standalone_mode=True)
            except SystemExit as exc:
                os._exit(exc.code if isinstance(exc.code, int) else 1)
            os._exit(99)
        os.close(ready_w)
        if not select.select([ready_r], [], [], 30)[0] or os.read(ready_r, 1) != b"L":
            os.kill(pid, signal.SIGKILL)  # the forked process never started loading: no verdict
            os.waitpid(pid, 0)
            os.close(ready_r)
            results.append([None, "never started"])
            continue
        time.sleep(rng.uniform(0.002, 0.06))
        os.kill(pid, signal.SIGINT)
        deadline, status = time.monotonic() + 10, None
        while status is None and time.monotonic() < deadline:
            done, code = os.waitpid(pid, os.WNOHANG)
            status = code if done else None
            time.sleep(0.01)
        os.close(ready_r)
        if status is None:  # Ctrl-C lost: the process went on loading
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            results.append([-1, "still running 10 s after SIGINT"])
            continue
        err.seek(0)
        lines = err.read().decode(errors="replace").strip().splitlines()
        results.append([os.waitstatus_to_exitcode(status), lines[-1] if lines else ""])
    print(json.dumps(results))
''')


@pytest.mark.skipif(sys.platform == "win32", reason="fork and SIGINT")
def test_ctrl_c_while_shipped_checkpoints_load_is_an_interruption(tmp_path):
    """30 real SIGINTs at random moments of loading: each says "interrupted" and exits 130 (a trial
    whose forked process never started loading gives no verdict; at least 20 must).

    Before the fix about one in three such trials (13 of 40, measured) said the shipped GAN
    checkpoint was corrupt and exited 2.
    """
    script = tmp_path / "trials.py"
    script.write_text(TRIALS)
    res = subprocess.run([sys.executable, str(script), "30", "7"], capture_output=True, text=True, cwd=ROOT,
                         timeout=600, check=False)
    assert res.returncode == 0, res.stderr
    results = [r for r in json.loads(res.stdout) if r[0] is not None]  # None: never started loading
    assert len(results) >= 20, res.stdout
    wrong = [(code, line) for code, line in results if code != 130 or not line.startswith("interrupted")]
    assert not wrong, f"{len(wrong)} of {len(results)} interrupted loads misreported: {wrong[:3]}"


@click.command()
@user_errors
def _cleanup_that_fails() -> None:
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt:
        raise UserError("checkpoint file 'seed-1.safetensors' is corrupt") from None  # raised while handling it


def test_an_error_raised_while_ctrl_c_is_handled_is_an_interruption():
    result = CliRunner().invoke(_cleanup_that_fails, [])
    assert result.exit_code == 130 and "interrupted" in result.stderr, result.output
    assert "corrupt" not in result.output
