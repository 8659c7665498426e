// pressrig sim: the simulated press as a frame on a real wire (TCP or a pseudo-terminal), for
// hardware-in-the-loop tests of the wire driver; with fault injection for testing how hosts cope.
#include <atomic>
#include <cmath>
#include <iostream>
#include <map>
#include <mutex>
#include <string>

#include "cli/abort_signals.hpp"
#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "cli/option_parsing.hpp"
#include "drivers/wire/frame_listener.hpp"
#include "drivers/wire/wire_text.hpp"
#include "drivers/wire/wire_uri.hpp"
#include "sim/wire_server/frame_session.hpp"

namespace pressrig::cli {

namespace {

constexpr const char* sim_usage =
    "usage: pressrig sim (--listen tcp://HOST:PORT | --pty PATH) [options]\n"
    "\n"
    "Serves the simulated press over the pressrig wire protocol (docs/wire-protocol.md), one host\n"
    "at a time (a caller is turned away with ERR 32 while the served host talks, and served once\n"
    "that host has been silent for half its watchdog period; on a pty, a host's lock on the device\n"
    "keeps a second host off), until interrupted. Hosts connect with\n"
    "`pressrig run --press tcp://HOST:PORT` or `--press serial:PATH`; the frame outlives a broken\n"
    "link, so a host can reconnect and resume (`--press tcp://HOST:PORT?resume=5`).\n"
    "\n"
    "options:\n"
    "  --listen tcp://HOST:PORT  listen on TCP (port 0: any free port; the URI is printed)\n"
    "  --pty PATH                open a pseudo-terminal and link its slave at PATH\n"
    "  --specimen MODEL          granular (default) or elastic\n"
    "  --specimen-param NAME=V   override a specimen model parameter (SI value), repeatable\n"
    "  --seed N                  seed of the simulated frame (default 1)\n"
    "  --speed max|realtime|Fx   max (default): virtual clock run on the host's credit, lock-step;\n"
    "                            realtime or F times real time (F >= 0.5): paced by the host clock\n"
    "  --once                    exit when the first host is gone (TCP: its connection closed;\n"
    "                            pty: the line hung up by --drop-after); otherwise serve until interrupted\n"
    "\n"
    "fault injection (times are frame times in s):\n"
    "  --drop-after T            close the connection (hang up the pty) as the slice that reaches T is\n"
    "                            sent: the host gets the stream up to the mark before it\n"
    "  --corrupt-at T            corrupt one sample line at T (its checksum fails)\n"
    "  --truncate-at T           cut one sample line in half at T\n"
    "  --gap-at T                leave out one sample at T (a sequence gap)\n"
    "  --stall-at T              stop the stream at T, keep the connection open\n"
    "  --delay-replies S         hold every reply back S seconds of host time\n"
    "  --trip-limit-at T         stop and report a limit trip (the first detector staged) at T\n"
    "  --break-at T              stop and report a specimen break at T\n"
    "\n"
    "exit codes: 0 stopped, 2 a frame setting refused, 5 cannot listen (port in use...), 64 bad option\n"
    "            (--specimen and a --listen host that is not a numeric address included); 1 is an internal\n"
    "            error (a bug: please report it)\n";

struct SimArgs {
  std::string listen;
  std::string pty;
  bool once = false;
  bool help = false;
  sim::SessionOptions session;
};

SimArgs parse_sim_args(const Args& args) {
  SimArgs parsed;
  sim::FaultPlan& faults = parsed.session.faults;
  const std::map<std::string, double*> fault_times{
      {"--drop-after", &faults.drop_at},          {"--corrupt-at", &faults.corrupt_at},
      {"--truncate-at", &faults.truncate_at},     {"--gap-at", &faults.gap_at},
      {"--stall-at", &faults.stall_at},           {"--delay-replies", &faults.reply_delay},
      {"--trip-limit-at", &faults.trip_limit_at}, {"--break-at", &faults.break_at}};
  auto value_of = [&](std::size_t& i) -> const std::string& { return option_value(args, i); };
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      parsed.help = true;
    } else if (arg == "--listen") {
      parsed.listen = value_of(i);
    } else if (arg == "--pty") {
      parsed.pty = value_of(i);
    } else if (arg == "--once") {
      parsed.once = true;
    } else if (arg == "--specimen") {
      parsed.session.specimen_model = value_of(i);
    } else if (arg == "--specimen-param") {
      add_specimen_parameter(value_of(i), parsed.session.specimen_parameters);
    } else if (arg == "--seed") {
      parsed.session.seed = parse_seed(value_of(i));
    } else if (arg == "--speed") {
      parsed.session.speed = parse_speed(value_of(i));
    } else if (const auto fault = fault_times.find(arg); fault != fault_times.end()) {
      *fault->second = parse_non_negative(arg, value_of(i));
    } else {
      throw UsageError{"unknown option \"" + arg + "\""};
    }
  }
  if (!parsed.help && parsed.listen.empty() == parsed.pty.empty())
    throw UsageError{"give exactly one of --listen tcp://HOST:PORT and --pty PATH"};
  return parsed;
}

}  // namespace

int sim_command(const Args& args, std::ostream& out, std::ostream& err) {
  SimArgs parsed;
  std::string host;
  std::uint16_t port = 0;
  try {
    parsed = parse_sim_args(args);
    if (!parsed.listen.empty()) {
      const std::string& uri = parsed.listen;
      const auto colon = uri.rfind(':');
      if (!uri.starts_with("tcp://") || colon == std::string::npos || colon < 6)
        throw UsageError{"--listen \"" + uri + "\": expected tcp://HOST:PORT"};
      host = uri.substr(6, colon - 6);
      if (!wire::unbracket_host(host))  // an IPv6 address in brackets, as sim prints it
        throw UsageError{"--listen \"" + uri + "\": an IPv6 host goes in brackets, as tcp://[::1]:0"};
      if (const std::string problem = wire::listen_host_problem(host); !problem.empty())
        throw UsageError{"--listen \"" + uri + "\": " + problem};
      const std::string port_text = uri.substr(colon + 1);
      std::size_t used = 0;
      unsigned long number = 0;
      try {
        number = std::stoul(port_text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (port_text.empty() || used != port_text.size() || number > 65535)
        throw UsageError{"--listen \"" + uri + "\": the port must be 0..65535"};
      port = static_cast<std::uint16_t>(number);
    }
  } catch (const UsageError& error) {
    err << "pressrig sim: " << error.message << "\n\n" << sim_usage;
    return exit_usage;
  }
  if (parsed.help) {
    out << sim_usage;
    return exit_ok;
  }
  try {
    check_specimen_options(parsed.session.specimen_model, parsed.session.specimen_parameters);
  } catch (const UsageError& error) {
    err << "pressrig sim: " << error.message << "\n\n" << sim_usage;
    return exit_usage;
  }
  try {
    sim::FrameSession probe(parsed.session);  // whatever else the frame refuses, before listening
  } catch (const std::invalid_argument& error) {
    err << "pressrig sim: " << error.what() << '\n';
    return exit_invalid_input;
  }

  std::mutex print;
  wire::ListenerOptions options;
  options.session = parsed.session;
  options.once = parsed.once;
  options.on_ready = [&](const std::string& uri) {
    std::lock_guard lock(print);
    out << "pressrig sim: listening on " << uri << std::endl;
  };
  options.on_note = [&](const std::string& note) {
    std::lock_guard lock(print);
    out << "pressrig sim: " << note << std::endl;
  };
  std::atomic<bool> stop{false};
  AbortSignals signals(stop, "stopping the simulated frame", "still stopping the simulated frame");
  try {
    if (!parsed.listen.empty())
      wire::serve_tcp(host, port, options, stop);
    else
      wire::serve_pty(parsed.pty, options, stop);
  } catch (const wire::ListenerError& error) {
    err << "pressrig sim: " << error.what() << '\n';
    return exit_io_error;
  }
  return exit_ok;
}

}  // namespace pressrig::cli
