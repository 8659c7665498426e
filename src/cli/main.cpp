// pressrig: experiment control and acquisition for servo presses. Dispatches to the subcommands.
#include <fcntl.h>

#include <cerrno>
#include <csignal>
#include <exception>
#include <iostream>
#include <string>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "cli/version.hpp"
#include "protocol/json_text.hpp"
#include "record/h5_handle.hpp"

namespace {

void print_usage(std::ostream& out) {
  out << "usage: pressrig <command> [options]\n"
         "\n"
         "commands:\n"
         "  run PROTOCOL       run a protocol file on a press (default: the embedded simulated press)\n"
         "  validate PROTOCOL  check a protocol file and show its stage plan (dry run)\n"
         "  inspect FILE.h5    summarise a recorded run\n"
         "  analyze FILE.h5    fit relaxations and compaction in a recorded run\n"
         "  sim --listen URI   serve the simulated press over TCP (or a pty: --pty PATH) for "
         "hardware-in-the-loop\n"
         "                     tests\n"
         "  dem SCENE.json     run a DEM scene (grains, walls, box control) into an HDF5 file\n"
         "  recover FILE.h5    let every HDF5 reader open the file of a run that was killed or crashed\n"
         "\n"
         "Each command takes --help. pressrig --version prints the version.\n";
}

// A launcher that closed stdin, stdout or stderr leaves the descriptor free: the run file would be opened
// on it and the progress text written into the HDF5 file. /dev/null takes it first (open() returns the lowest
// free descriptor, and the lower ones are open by the time each is reached).
void occupy_closed_standard_descriptors() {
  for (int fd = 0; fd <= 2; ++fd)
    if (fcntl(fd, F_GETFD) == -1 && errno == EBADF) open("/dev/null", fd == 0 ? O_RDONLY : O_WRONLY);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pressrig::cli;
  pressrig::record::h5::skip_library_shutdown_at_exit();
  // Under a file-size limit (a shell's ulimit -f) a write past it would kill the process by default, the
  // file unfinished and no word said; ignored, it fails with EFBIG like a full disk, which every recorder
  // reports (exit 5, the file keeping its last flush).
  std::signal(SIGXFSZ, SIG_IGN);
  // A reader of stdout that went away (`| head`, a closed terminal under `| tee`) would kill the run mid-way
  // with the specimen loaded and the file unfinished; ignored, a write to it fails and the run goes on to its
  // end or its safe ending.
  std::signal(SIGPIPE, SIG_IGN);
  occupy_closed_standard_descriptors();
  if (argc < 2) {
    print_usage(std::cerr);
    return exit_usage;
  }
  const std::string command = argv[1];
  const Args args(argv + 2, argv + argc);
  try {
    if (command == "run") return run_command(args, std::cout, std::cerr);
    if (command == "validate") return validate_command(args, std::cout, std::cerr);
    if (command == "inspect") return inspect_command(args, std::cout, std::cerr);
    if (command == "analyze") return analyze_command(args, std::cout, std::cerr);
    if (command == "sim") return sim_command(args, std::cout, std::cerr);
    if (command == "dem") return dem_command(args, std::cout, std::cerr);
    if (command == "recover") return recover_command(args, std::cout, std::cerr);
    if (command == "--help" || command == "-h" || command == "help") {
      print_usage(std::cout);
      return exit_ok;
    }
    if (command == "--version") {
      std::cout << "pressrig " << version << '\n';
      return exit_ok;
    }
  } catch (const std::exception& error) {
    std::cerr << "pressrig " << command << ": internal error: " << error.what() << '\n';
    return exit_internal_error;
  }
  std::cerr << "pressrig: unknown command \"" << pressrig::protocol::displayable(command) << "\"\n\n";
  print_usage(std::cerr);
  return exit_usage;
}
