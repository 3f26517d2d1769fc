"""``rig`` run in-process: (exit code, stdout, stderr) of ``rig.cli.main(argv)``."""

import io
from contextlib import redirect_stderr, redirect_stdout

from rig.cli import main


def rig(*argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            main([str(a) for a in argv])
            code = 0
        except SystemExit as e:
            code = e.code
    return code, out.getvalue(), err.getvalue()
