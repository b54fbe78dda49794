#pragma once
// The `shakearray` tool's command line, as a function: apps/shakearray/main.cpp calls it,
// and so does the Python module's entry point (`python3 -m shakearray ...`), so that both
// are one tool with the same subcommands, options and outputs (docs/cli.md). The
// subcommands live in this room (commands.hpp), each a thin layer over the libraries.

namespace shakearray {

/// Parses argv (argv[0] the program's name), runs the subcommand, returns the exit code:
/// 0, 1 for an error (one line on stderr), 2 for a usage error, 3 for a run that did not end
/// well (docs/cli.md). Installs the interrupt cleanup (SIGINT, SIGTERM leave no partial output).
int run_cli(int argc, char** argv);

}  // namespace shakearray
