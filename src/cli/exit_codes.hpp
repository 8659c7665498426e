// Exit codes of the `pressrig` executable: each kind of ending has its own, so scripts can tell them apart.
#pragma once

namespace pressrig::cli {

enum ExitCode : int {
  exit_ok = 0,
  exit_internal_error = 1,  // a bug: an exception nobody expected
  exit_invalid_input = 2,   // a protocol file, scene or data file that is malformed or unphysical
  exit_limit_tripped = 3,   // the run ended safely on a limit trip
  exit_press_failure = 4,   // link lost, frame fault, e-stop: the run ended failed
  exit_io_error = 5,        // a file that could not be read or written
  exit_usage = 64,          // a bad command-line flag or argument
  exit_aborted = 130,       // the operator interrupted the run (Ctrl-C, SIGTERM, SIGHUP)
};

}  // namespace pressrig::cli
