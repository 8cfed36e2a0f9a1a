// helmtune_log_core: the testable parts of helmtune-log, the desk tool for recorded trials
// (MCAP files written by helmtune::recording::Recorder).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "helmtune/mcap/mcap.hpp"
#include "helmtune/transport/node.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::log {

// The helmtune message type of a channel: its topic and schema name must both be known.
std::optional<transport::MessageType> channel_type(
    const mcap::Channel& channel, const std::map<std::uint16_t, mcap::Schema>& schemas);

// Enumerator names as in the IDL (MODE_HEADING_HOLD, ...).
std::string enum_name(msg::Mode v);
std::string enum_name(msg::RelayState v);
std::string enum_name(msg::Estimator v);
std::string enum_name(msg::IdentificationPhase v);
std::string enum_name(msg::ProposalState v);
std::string enum_name(msg::ValidationState v);
std::string enum_name(msg::CommandKind v);
std::string enum_name(msg::CommandResult v);
std::string enum_name(msg::EventSeverity v);
std::string enum_name(msg::ModelMethod v);

// CSV columns of a type: log_time_ns, then every IDL field (nested as gains.k_i).
std::vector<std::string> csv_header(transport::MessageType type);

struct TopicInfo {
  std::uint16_t channel_id = 0;
  std::string topic;
  std::string schema;
  bool known = false;
  std::uint64_t count = 0;
  double rate_hz = 0.0;  // (count - 1) / (last - first log time); 0 below two messages
};

struct ProposalInfo {
  std::uint32_t proposal_id = 0;
  double inertia = 0.0;
  double quadratic_drag = 0.0;
  double bias_torque = 0.0;
  std::string state;  // final, e.g. PROPOSAL_PENDING
};

struct ExperimentInfo {
  std::uint32_t experiment_id = 0;
  std::string phase;                     // final, e.g. PHASE_IDENTIFIED
  std::string reason;                    // final, empty unless FAILED / ABORTED
  std::uint64_t end_ns = 0;              // log time of its last IdentificationStatus
  std::optional<ProposalInfo> proposal;  // the newest proposal of this experiment
  bool recorded = false;                 // its ExperimentData is in the file (identify)
  std::uint64_t steps = 0;               // control steps and compass samples it holds
  std::uint64_t compass_samples = 0;
};

struct LogInfo {
  std::filesystem::path path;
  std::string vehicle_id;
  std::string agent_version;
  std::uint64_t start_ns = 0;  // log time of the first and last message
  std::uint64_t end_ns = 0;
  double duration_s = 0.0;
  std::uint64_t file_bytes = 0;
  std::uint64_t messages = 0;
  std::vector<TopicInfo> topics;            // by channel id
  std::vector<ExperimentInfo> experiments;  // by experiment id
  std::vector<std::string> warnings;        // reader and decoding problems
};

// Reads the whole file. Throws mcap::Error (naming the path) if it is not a readable MCAP file.
LogInfo read_info(const std::filesystem::path& path);
void print_info(const LogInfo& info, std::ostream& out);

// "2025-12-06T05:46:40.000Z"
std::string utc_time(std::uint64_t unix_ns);

// RFC 4180 field: always quoted, quotes doubled.
std::string csv_quote(const std::string& field);

struct ExportResult {
  std::vector<std::filesystem::path> files;
  std::uint64_t rows = 0;
  std::vector<std::string> warnings;
};

// One CSV per known topic in `dir` (created if missing). Throws mcap::Error for a bad file and
// std::runtime_error when a CSV cannot be written.
ExportResult export_csv(const std::filesystem::path& path, const std::filesystem::path& dir);

struct PsdCurve {
  std::string estimator;         // "EB" or "KF"
  double segment_start_s = 0.0;  // since the first message
  double segment_length_s = 0.0;
  std::vector<double> frequency_hz;
  std::vector<double> density;   // [deg^2/Hz]
  double upper_band_mean = 0.0;  // mean density over fs/4 .. fs/2 [deg^2/Hz]
};

struct ReportResult {
  std::vector<std::filesystem::path> files;  // SVGs and index.html
  std::vector<PsdCurve> psd;  // one per estimator with a heading-hold segment of >= 64 s
  std::vector<std::string> warnings;
};

// Heading, rudder and relay plots, the rudder PSD per estimator and index.html in `dir`.
ReportResult write_report(const std::filesystem::path& path, const std::filesystem::path& dir);
// "psd upper-band EB 3.7 deg^2/Hz, KF 0.04 deg^2/Hz" (or why there is none).
std::string psd_summary(const ReportResult& report);

struct ReplayOptions {
  double rate = 1.0;   // times the recorded timing
  int domain_id = -1;  // < 0: the transport's default
  bool loop = false;
  double wait_readers_s = 0.0;  // wait this long for a telemetry reader before starting
  // Republish under the recorded vehicle ids, not replay_vehicle_id(): refused for a vehicle
  // heard on the domain (its status or telemetry within 3 s).
  bool as_recorded = false;
  // Transport, peers, interfaces, profiles (network_options.hpp); its domain_id and name are
  // replaced by domain_id above and "helmtune-log-replay".
  transport::NodeOptions network;
};

// "replay-charlie" for "charlie" (an id that already starts with "replay-" is kept).
std::string replay_vehicle_id(const std::string& recorded_id);

// Republishes every vehicle message on its topic with the type's QoS, under
// replay_vehicle_id() of its vehicle (or the recorded id with as_recorded), one DDS node per
// vehicle in the replay role (helmtune/transport/roles.hpp); returns messages written.
// Commands and heartbeats are never republished, nor ExperimentData, which the agent only
// records.
// `stop` (may be null) is polled between messages. Throws mcap::Error for a bad file.
std::uint64_t replay(const std::filesystem::path& path, const ReplayOptions& options,
                     const std::atomic<bool>* stop, std::ostream& log);

}  // namespace helmtune::log
