// Agent configuration, loaded from a JSON file (config/charlie.json describes the paper's
// Charlie). Every key is checked on load: a bad file stops the agent before it starts, with
// a message that names the key, the value and what is allowed. Angles are degrees in the
// file and radians here.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "helmtune/angles.hpp"
#include "helmtune/autopilot.hpp"
#include "helmtune/validation.hpp"
#include "helmtune/vessel_sim.hpp"

namespace helmtune::agent {

// The vehicle's devices (config key `vehicle`; absent: the simulated vessel). A field
// vehicle takes its heading from an NMEA compass (serial or UDP) or gpsd, its speed over
// ground from the same NMEA stream (RMC/VTG) or gpsd, n^2 from the config or the NMEA RPM
// sentence, and steers a Pololu Maestro servo controller.
enum class HeadingSourceKind { kSim, kNmeaSerial, kNmeaUdp, kGpsd };
const char* to_string(HeadingSourceKind kind);  // "sim", "nmea_serial", "nmea_udp", "gpsd"

struct SerialPortConfig {
  std::string device;
  int baud = 4800;
};

struct HeadingSourceConfig {
  HeadingSourceKind kind = HeadingSourceKind::kSim;
  SerialPortConfig serial{"/dev/ttyUSB0", 4800};  // nmea_serial
  std::string bind_address = "0.0.0.0";           // nmea_udp
  int udp_port = 10110;
  std::string source_address;             // nmea_udp: only from this IPv4 address
  bool require_checksum = false;          // NMEA
  std::optional<double> declination_rad;  // NMEA HDM / HDG without variation
  std::string gpsd_host = "localhost";    // gpsd
  std::string gpsd_port = "2947";
  double retry_s = 1.0;  // reopen a missing device this often
};

enum class PropellerSourceKind { kConfig, kNmeaRpm };
struct PropellerSourceConfig {
  PropellerSourceKind kind = PropellerSourceKind::kConfig;  // kConfig: propeller_n2_v
  double n2_per_rpm2 = 0.0;                                 // n^2 [V] = n2_per_rpm2 * rpm^2
  double stale_s = 5.0;                                     // older RPM: the configured n^2 again
};

enum class RudderActuatorKind { kSim, kMaestro };
struct MaestroConfig {
  SerialPortConfig serial{"/dev/ttyACM0", 115200};
  int channel = 0;
  double centre_us = 1500.0;                // pulse at rudder 0
  double us_per_deg = 14.0;                 // pulse change per rudder degree
  int sign = 1;                             // -1: a positive rudder is a shorter pulse
  double min_us = 1000.0, max_us = 2000.0;  // the servo's safe pulse range; it must
                                            // hold centre +- us_per_deg * rudder.max_deg
  int feedback_channel = -1;                // rudder-angle potentiometer input; -1: none
  double feedback_centre_counts = 512.0;    // 0..1023 at rudder 0
  double feedback_counts_per_deg = 8.0;
};

struct VehicleConfig {
  HeadingSourceConfig heading;
  PropellerSourceConfig propeller;
  RudderActuatorKind rudder = RudderActuatorKind::kSim;
  MaestroConfig maestro;
  // An experiment is refused, or aborted, when the speed over ground differs from the one at
  // its start by more than this [m/s]; 0: not checked (no GPS).
  double speed_band_mps = 0.0;

  bool simulated() const { return heading.kind == HeadingSourceKind::kSim; }
};

// What the agent does when no ground station has been heard for ground_link_timeout_s
// (the failsafe actions of ArduPilot's GCS failsafe, per mode). A running experiment is
// always aborted to heading hold.
enum class LinkLossAction {
  kContinue,     // stay in the mode
  kHeadingHold,  // hold the heading the boat has now
  kIdle,         // rudder centred
};
const char* to_string(LinkLossAction action);  // "continue", "heading_hold", "idle"

// When a relay experiment may end (besides its time limit and safety band).
enum class EndRule {
  kConsistency,  // the paper's rule only: N consistent half-period pairs
  kIntervals,    // also as soon as the refined fit's 95 % intervals of I_r and k_rr are tight
};
const char* to_string(EndRule rule);  // "consistency", "intervals"

struct IdentificationConfig {
  EndRule end_rule = EndRule::kIntervals;
  double interval_target = 0.02;  // half-width of the 95 % intervals, relative to the value
};

// The validation step after an approval (validation.hpp): its size and duration, and how far
// a measured figure may fall outside the predicted band in a single step at sea.
struct ValidationConfig {
  double step_rad = deg_to_rad(30.0);  // also the step the proposals predict
  double duration_s = 60.0;
  // The step starts from a settled hold: the heading error within 10 % of the step this long.
  double settle_s = 10.0;
  ValidationTolerance tolerance;
};

struct SafetyConfig {
  double ground_link_timeout_s = 10.0;  // no ground station heard for this long: act
  LinkLossAction manual_link_loss = LinkLossAction::kHeadingHold;     // or kIdle
  LinkLossAction heading_hold_link_loss = LinkLossAction::kContinue;  // or kIdle
  double command_max_age_s = 3.0;  // a command older than this is refused as expired
};

// How the agent's DDS participant talks when no profiles file is given (the transport's
// Transport: local, network, udp; docs/network.md).
enum class DdsTransport { kLocal, kNetwork, kUdp };
const char* to_string(DdsTransport transport);  // "local", "network", "udp"

struct DdsConfig {
  int domain_id = 0;
  std::string profiles_file;                     // empty: configured from code, by `transport`
  std::string profile = "helmtune_participant";  // participant profile in profiles_file
  DdsTransport transport = DdsTransport::kLocal;
  std::vector<std::string> peers;       // unicast initial peers, "10.0.0.2[:7412]"
  std::vector<std::string> interfaces;  // interface allow-list, names or IPv4 addresses
  bool network = false;                 // transport == kNetwork (the older key dds.network)
  // dds.security.directory: the vehicle's DDS Security identity (helmtune-certs); empty: off.
  std::string security_dir;
};

// How the black box compresses its MCAP chunks ("none", "zstd", "lz4").
enum class RecordingCompression { kNone, kZstd, kLz4 };

// The black box (idl/recording): every message published and command received.
struct RecordingConfig {
  bool enabled = true;
  std::string directory = "logs";  // relative: to the configuration file
  double rotate_mb = 256.0;        // a new file beyond this size
  double rotate_minutes = 60.0;    // or after this long
  double min_free_mb = 512.0;      // stop recording below this free disk space
  double max_total_mb = 0.0;       // delete the oldest recordings beyond this (0: keep all)
  RecordingCompression compression = RecordingCompression::kZstd;
};

struct AgentConfig {
  std::string vehicle_id = "charlie";
  double control_rate_hz = 8.0;
  double status_rate_hz = 1.0;
  // Telemetry sent on the link (a slow radio): every step's is recorded on the boat, every
  // control_rate_hz / telemetry_rate_hz-th is published, and any step with an answer or an
  // event. 0: control_rate_hz (all). The control loop is untouched.
  double telemetry_rate_hz = 0.0;
  AutopilotConfig autopilot;   // vehicle, estimator, experiment, design, gains
  VehicleConfig vehicle;       // the devices; default: the simulated vessel
  VesselSimConfig simulation;  // the simulated vessel (when vehicle is simulated)
  SafetyConfig safety;
  IdentificationConfig identification;  // experiment.end_rule, experiment.interval_target
  ValidationConfig validation;
  DdsConfig dds;
  std::string state_dir = "state";  // approved gains live here (relative: to the file)
  RecordingConfig recording;
  std::string source_text;  // the file as read, for the recording's header
};

// Throws ConfigError. `path` is used for messages and to resolve relative paths.
AgentConfig load_config(const std::string& path);
AgentConfig parse_config(const std::string& json_text, const std::string& source_name);

// The agent's command-line options that replace a configuration key. Each value gets the
// checks of its key; relative paths are relative to the current directory.
struct ConfigOverrides {
  std::optional<int> domain_id;           // --domain
  std::optional<std::string> vehicle_id;  // --vehicle
  std::optional<std::string> state_dir;   // --state-dir
  std::optional<std::string> record_dir;  // --record-dir
  bool no_record = false;                 // --no-record
  // The network options (helmtune/transport/network_options.hpp). --network / --udp replace
  // dds.transport and drop dds.profiles_file; --profiles replaces dds.profiles_file; --peer
  // and --interface replace dds.peers and dds.interfaces and, on transport local without a
  // profiles file, make it udp.
  std::optional<DdsTransport> transport;               // --network, --udp
  std::optional<std::vector<std::string>> peers;       // --peer
  std::optional<std::vector<std::string>> interfaces;  // --interface
  std::optional<std::string> profiles_file;            // --profiles
  std::optional<std::string> profile;                  // --profile
  std::optional<std::string> security_dir;             // --security (replaces dds.security)
};

// Throws ConfigError naming the option, e.g. "--domain must be an integer in [0, 232], got -3".
void apply_overrides(AgentConfig& config, const ConfigOverrides& o);

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace helmtune::agent
