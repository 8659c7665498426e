// FrameParameters: the physical and controller constants of a simulated load frame.
//
// A value type filled in by whoever builds a SimulatedFrame (the in-process press, the wire server, tests),
// checked once by validate() at construction. Defaults describe a 300 kN servo frame fast enough for the
// paper's press (fastest strain step 9.8e-3 1/s on 7.62 cm = 0.75 mm/s). SI units throughout.
#pragma once

#include <cstdint>
#include <string>

namespace pressrig::sim {

struct FrameParameters {
  double servo_rate = 1000.0;        // Hz: servo loop and segment generator rate
  double max_speed = 10e-3;          // m/s: crosshead speed limit
  double max_acceleration = 5.0;     // m/s^2: crosshead acceleration limit (servo-hydraulic actuator)
  double frame_stiffness = 1e8;      // N/m: load train stiffness (compliance 1e-8 m/N)
  double load_capacity = 300e3;      // N: hard limit (e-stop)
  double stroke = 0.1;               // m: usable travel, centred on position 0 (hard limit, e-stop)
  double initial_gap = 0.0;          // m: platen-to-specimen gap at position 0

  double load_noise = 0.5;                 // N rms
  double load_resolution = 300e3 / 8388608.0;  // N: 24-bit signed converter over the capacity
  double position_noise = 0.05e-6;         // m rms
  double position_resolution = 0.01e-6;    // m
  double strain_noise = 1e-7;              // rms, extensometer
  double strain_resolution = 1e-9;

  // Closed-loop bandwidth of every control mode. The controller divides by the plant gain (1 for position,
  // the load-train stiffness for load, the specimen's share of the travel for strain), an idealisation of the
  // adaptive gains of real controllers; `min_stiffness` bounds that gain when the platen is off the specimen.
  double control_bandwidth = 25.0;   // Hz
  // Integral action (Hz, 0 = none): removes the steady error left when the plant model is off (a relaxing
  // specimen is softer than its tangent). At most control_bandwidth / 4, which keeps the loop overdamped.
  double integral_bandwidth = 5.0;
  double min_stiffness = 1e6;        // N/m
  // Load control with the platen off the specimen (it carries no load): the integral holds and the crosshead
  // seeks the specimen no faster than this, as a controller's contact-seeking approach does. Driven by the
  // error alone it came on at the full 10 mm/s and hit a 22 N setpoint with 739 N.
  double contact_approach_speed = 0.1e-3;  // m/s
  double unload_rate = 1000.0;       // N/s: load ramp of the `unload` limit action

  std::string serial = "SIM-0001";

  // Throws std::invalid_argument "SimulatedFrame: <field> = <value> must be ...".
  void validate() const;
};

}  // namespace pressrig::sim
