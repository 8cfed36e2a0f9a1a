// helmtune_log_core: the testable parts of helmtune-log, the desk tool for recorded trials
// (MCAP files written by helmtune::recording::Recorder).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "helmtune/describe/describe.hpp"
#include "helmtune/mcap/mcap.hpp"
#include "helmtune/mcap/salvage.hpp"
#include "helmtune/transport/node.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::log {

// The helmtune message type of a channel: its topic and schema name must both be known.
std::optional<transport::MessageType> channel_type(
    const mcap::Channel& channel, const std::map<std::uint16_t, mcap::Schema>& schemas);

// Enumerator names as in the IDL (MODE_HEADING_HOLD, ...), the number of an unknown one.
template <describe::IdlEnum E>
std::string enum_name(E v) {
  return describe::name_or_number(v);
}

// Bad command-line input (an unknown topic, a bad time, --start after --end, OUT the same
// file as IN): what() says what is wrong.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Export CSV columns of a type: log_time_ns, t_s (seconds since the first message of the
// first file), recorded_by (source_label()), file, then every IDL field (nested as gains.k_i). With
// `degrees` every *_rad field is *_deg and every *_rps field *_dps.
std::vector<std::string> csv_header(transport::MessageType type, bool degrees = false);

struct TopicInfo {
  std::uint16_t channel_id = 0;
  std::string topic;
  std::string schema;
  std::string schema_encoding;   // e.g. omgidl
  std::string message_encoding;  // e.g. cdr
  bool known = false;
  std::uint64_t count = 0;
  std::uint64_t first_ns = 0;  // log time of its first and last message
  std::uint64_t last_ns = 0;
  double rate_hz = 0.0;  // (count - 1) / (last - first log time); 0 below two messages
};

// Chunks of one compression ("none", "zstd", "lz4"): how many and their bytes as stored and
// uncompressed.
struct CompressionInfo {
  std::string name;
  std::uint64_t chunks = 0;
  std::uint64_t stored_bytes = 0;
  std::uint64_t uncompressed_bytes = 0;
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
  std::string library;  // of the Header record
  std::string profile;
  std::string vehicle_id;
  std::string agent_version;
  std::string source;          // source_label()
  std::uint64_t start_ns = 0;  // log time of the first and last message
  std::uint64_t end_ns = 0;
  double duration_s = 0.0;
  // The trial's own time: the loop_time_s its first vehicle's telemetry covers (a restart's
  // jump back bridged by the log time), over trial_log_s of log time between the same
  // messages. trial_s / trial_log_s is the speed the agent ran at (10 for --speed 10).
  double trial_s = 0.0;
  double trial_log_s = 0.0;
  std::uint64_t file_bytes = 0;
  std::uint64_t messages = 0;
  bool indexed = false;  // read through its Summary section (false: the Data section scanned)
  std::uint64_t chunks = 0;
  std::vector<CompressionInfo> compression;  // by name
  std::uint32_t attachments = 0;             // as the Statistics record says
  std::vector<mcap::Metadata> metadata;      // in file order
  std::vector<TopicInfo> topics;             // by channel id
  std::vector<ExperimentInfo> experiments;   // by experiment id
  std::vector<std::string> warnings;         // reader and decoding problems
};

// Reads the whole file. Throws mcap::Error (naming the path) if it is not a readable MCAP file.
LogInfo read_info(const std::filesystem::path& path);
struct PrintOptions {
  bool full_metadata = false;  // metadata values whole, not cut at the first line or 60 bytes
};
void print_info(const LogInfo& info, std::ostream& out, const PrintOptions& options = {});

// Several files together: summed counts, the time span of all, per topic over all files.
struct TotalInfo {
  std::size_t files = 0;
  std::uint64_t file_bytes = 0;
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  double duration_s = 0.0;
  double trial_s = 0.0;  // summed over the files (LogInfo)
  double trial_log_s = 0.0;
  std::vector<CompressionInfo> compression;
  std::vector<TopicInfo> topics;     // by topic; channel_id unused
  std::vector<std::string> sources;  // distinct, in file order
  // Messages recorded by more than one source (e.g. boat and station), as export --dedupe
  // finds them; set by count_duplicates().
  std::optional<std::uint64_t> duplicates;
  double dedupe_window_s = 0.0;
};
TotalInfo total_info(const std::vector<LogInfo>& infos);
void print_total(const TotalInfo& total, std::ostream& out);

// Who recorded a file, from its "helmtune" metadata: "agent <vehicle>" (a vehicle's black
// box, rotations included), "ground <sender>" (a station), else the file name without the
// rotation's time stamp, else the file name.
std::string source_label(const std::filesystem::path& path, const std::vector<mcap::Metadata>& md);

// --start / --end: seconds since the first message of the first file ("90", "12.5"), or a
// UTC time "2025-12-06T05:46:40Z" (fractions of a second allowed, Z optional, T or space).
struct TimePoint {
  bool absolute = false;
  double seconds = 0.0;       // relative
  std::uint64_t unix_ns = 0;  // absolute
  std::string text;           // as given
};
// Throws UsageError naming `option` and the text.
TimePoint parse_time_point(const std::string& text, const std::string& option);
// The log time of `t` for a set of files whose first message is at `first_ns`.
std::uint64_t resolve_time(const TimePoint& t, std::uint64_t first_ns);

// "2025-12-06T05:46:40.000Z"
std::string utc_time(std::uint64_t unix_ns);

// RFC 4180 field: always quoted, quotes doubled.
std::string csv_quote(const std::string& field);

struct ExportOptions {
  std::vector<std::string> topics;  // as in the files' channels; empty: every helmtune topic
  std::optional<TimePoint> start;   // inclusive
  std::optional<TimePoint> end;     // inclusive
  bool degrees = false;             // *_rad as *_deg, *_rps as *_dps
  // Drop a message whose topic and bytes equal those of a message already exported from
  // another source (source_label()) within dedupe_window_s of log time.
  bool dedupe = false;
  double dedupe_window_s = 5.0;
};

struct ExportResult {
  std::vector<std::filesystem::path> files;
  std::uint64_t rows = 0;
  std::map<std::string, std::uint64_t> rows_by_topic;
  std::uint64_t duplicates = 0;  // dropped by dedupe
  std::uint64_t restated = 0;    // a rotated file's copies of the state in the file before
  std::uint64_t first_ns = 0;    // the first message of the files (t_s = 0)
  std::uint64_t start_ns = 0;    // the range exported
  std::uint64_t end_ns = 0;
  std::vector<std::string> warnings;
};

// One CSV per topic in `dir` (created if missing), the messages of every file merged in log
// time order (ties: the files' order). Throws mcap::Error for a bad file, UsageError for a bad
// option (nothing written) and std::runtime_error when a CSV cannot be written.
ExportResult export_csv(const std::vector<std::filesystem::path>& paths,
                        const std::filesystem::path& dir, const ExportOptions& options = {});
ExportResult export_csv(const std::filesystem::path& path, const std::filesystem::path& dir);

// The cross-source duplicates of several files (what export --dedupe drops over the whole
// time range).
std::uint64_t count_duplicates(const std::vector<std::filesystem::path>& paths, double window_s);

struct RecoverOptions {
  bool force = false;  // replace an existing OUT (never IN)
  // Of the rewritten chunks; default that of IN's first chunk (none without chunks).
  std::optional<mcap::Compression> compression;
};

struct RecoverResult {
  std::filesystem::path in;
  std::filesystem::path out;
  mcap::SalvageReport scan;
  std::uint64_t messages = 0;  // written to OUT
  std::uint64_t chunks = 0;    // in OUT
  std::size_t channels = 0;    // in OUT
  std::size_t schemas = 0;
  std::size_t metadata_records = 0;  // IN's and one named "recovery"
  std::string compression;           // of OUT's chunks
  std::uint64_t out_bytes = 0;
  std::uint64_t dropped = 0;  // messages on a channel without a Channel record
  // Estimated messages lost in the cut chunk (from the bytes per message of the chunks
  // read); nullopt when there is nothing to estimate from.
  std::optional<std::uint64_t> lost_estimate;
  std::vector<std::string> warnings;
};

// Rewrites IN, a file that was not closed or is damaged, into OUT: an indexed MCAP file with
// Summary, Chunk Indexes, Statistics and Footer holding every message the scan could use
// (mcap::salvage), its schemas, channels and metadata. IN is never written; OUT is written to
// a temporary file beside it, checked, fsynced and renamed. Throws UsageError (OUT is IN, OUT
// exists without force), mcap::Error (IN unreadable or not MCAP) or std::runtime_error (OUT
// cannot be written; nothing is left behind).
RecoverResult recover(const std::filesystem::path& in, const std::filesystem::path& out,
                      const RecoverOptions& options = {});
void print_recovery(const RecoverResult& result, std::ostream& out);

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
