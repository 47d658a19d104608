"""One long-lived process running cosim commands for tests/core/test_hostile_inputs.py, under
the address-space and file-size limits given on its command line (``MEMORY FILE_SIZE``).

Requests are JSON lines on stdin (argv, cwd, env, tmp); each answer is one line
``@@result@@ {"code", "stdout", "stderr", "seconds"}`` on stdout. Starting a process per case
costs seconds of imports; a hang or a memory blow-up kills this worker, and the test harness
starts a fresh one.
"""

import contextlib
import io
import json
import os
import resource
import sys
import tempfile
import time


def main() -> None:
    memory, file_size = int(sys.argv[1]), int(sys.argv[2])
    resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    resource.setrlimit(resource.RLIMIT_FSIZE, (file_size, file_size))
    from cosim.cli.commands import main as cosim_main
    from cosim.fmi import cache, description

    proto = sys.stdout
    proto.write("@@ready@@\n")
    proto.flush()
    for line in sys.stdin:
        req = json.loads(line)
        saved = dict(os.environ)
        os.environ.update(req["env"])
        os.chdir(req["cwd"])
        tempfile.tempdir = req["tmp"]
        out, err = io.StringIO(), io.StringIO()
        t0 = time.perf_counter()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = cosim_main(req["argv"])
        except BaseException as exc:  # noqa: BLE001 - reported to the test
            code = -1
            err.write(f"worker: {type(exc).__name__}: {exc}")
        finally:
            seconds = time.perf_counter() - t0
            cache.cleanup()
            description._parse.cache_clear()
            tempfile.tempdir = None
            os.environ.clear()
            os.environ.update(saved)
        result = {"code": code, "stdout": out.getvalue(), "stderr": err.getvalue(), "seconds": seconds}
        proto.write("@@result@@ " + json.dumps(result) + "\n")
        proto.flush()


if __name__ == "__main__":
    main()
