// shakearray: the command-line tool (experiments/cli/cli.hpp holds it, so that the Python
// module's entry point is the same tool).
#include "shakearray/experiments/cli/cli.hpp"

int main(int argc, char** argv) { return shakearray::run_cli(argc, argv); }
