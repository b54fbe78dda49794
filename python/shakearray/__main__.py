"""`python3 -m shakearray SUBCOMMAND ...`: the shakearray tool, with Python compensators.

The same tool as the `shakearray` command (the same subcommands, options and outputs:
docs/cli.md), run inside this interpreter, so that a Python file of compensators can be
loaded with `--plugin FILE.py`: the file is run first (as a script is, its folder on
sys.path), and every compensator it registers with shakearray.register_compensator is then
a built-in for every subcommand. Shared-library plugins (`--plugin FILE.so`) load as in the
`shakearray` command.
"""

import os
import runpy
import sys


def _load_python_plugins(args):
    """Runs each `--plugin FILE.py` and returns the arguments without them."""
    rest = []
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--plugin" and i + 1 < len(args) and args[i + 1].endswith(".py"):
            path = args[i + 1]
            if not os.path.isfile(path):
                sys.stderr.write(f"shakearray: error: plugin '{path}' does not exist\n")
                sys.exit(1)
            folder = os.path.dirname(os.path.abspath(path))
            sys.path.insert(0, folder)
            try:
                runpy.run_path(path, run_name="shakearray_plugin")
            except Exception as e:  # noqa: BLE001 (any failure of the user's file refuses it)
                message = " ".join(str(e).split())
                sys.stderr.write(f"shakearray: error: plugin '{path}' failed while it loaded: "
                                 f"{type(e).__name__}: {message}\n")
                sys.exit(1)
            finally:
                sys.path.remove(folder)
            i += 2
            continue
        rest.append(a)
        i += 1
    return rest


def main():
    from . import _core

    args = _load_python_plugins(sys.argv[1:])
    sys.stdout.flush()
    return _core._cli(args)


if __name__ == "__main__":
    sys.exit(main())
