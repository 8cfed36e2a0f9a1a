// The ground station's view-model: what the station received in, what the screen shows and
// which commands to send out. Pure: no ncurses, no DDS, no clock (times are passed in as
// local monotonic seconds). The DDS adapter converts messages to the structs below; the
// ncurses front end draws Screen and feeds keys back.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

namespace helmtune::ground {

// ---- Inputs (SI, as on the wire; headings in [0, 2 pi)) ----------------------------------

enum class Mode { kIdle, kManual, kHeadingHold, kSelfOscillation, kFailsafe };
enum class RelayState { kOff, kHigh, kLow };
enum class Estimator { kEulerBackward, kKalman };
enum class Phase { kNotStarted, kCollecting, kConverged, kIdentified, kFailed, kAborted };
enum class ProposalState { kPending, kApproved, kRejected, kSuperseded, kApproving };
enum class CommandKind {
  kSetHeading,
  kStartExperiment,
  kAbort,
  kApprove,
  kReject,
  kSetEstimator,
  kManualRudder,
  kIdle,
  kChooseModel,
  kRevert,
  kValidateStep,
};
enum class AckResult { kAccepted, kRejected, kExpired };
enum class EventLevel { kInfo, kWarning, kError };
// The estimate of the yaw model gains are designed from (IDL order).
enum class ModelMethod { kPaperDf, kCorrectedDf, kRefined };
inline constexpr std::size_t kModelMethods = 3;

const char* to_string(Mode m);         // "IDLE", "HEADING_HOLD", ...
const char* to_string(CommandKind k);  // "SET_HEADING", ...
const char* to_string(Phase p);        // "COLLECTING", ...
const char* to_string(ModelMethod m);  // "PAPER DF", "CORRECTED DF", "REFINED"

struct Telemetry {
  double loop_time_s = 0.0;
  Mode mode = Mode::kIdle;
  double heading_rad = 0.0, reference_rad = 0.0, heading_error_rad = 0.0;
  double yaw_rate_rps = 0.0;
  double rudder_cmd_rad = 0.0, rudder_max_rad = 0.0;
  RelayState relay = RelayState::kOff;
  double relay_input_rad = 0.0, relay_output_rad = 0.0, relay_hysteresis_rad = 0.0;
  Estimator estimator = Estimator::kKalman;
  double compass_age_s = 0.0;
  std::uint32_t seq = 0;
};

struct Identification {
  std::uint32_t experiment_id = 0;
  Phase phase = Phase::kNotStarted;
  std::uint32_t collected = 0, required = 0;
  double spread_amplitude = 0.0, spread_period = 0.0, spread_hysteresis = 0.0;
  double spread_threshold = 0.0;  // fractions; < 0: not yet known
  double amplitude_rad = 0.0, offset_rad = 0.0, period_s = 0.0, hysteresis_measured_rad = 0.0;
  double time_high_s = 0.0, time_low_s = 0.0, bias_torque = 0.0;
  double elapsed_s = 0.0, time_limit_s = 0.0;
  std::string reason;
};

struct Gains {
  double k_i = 0.0, k_p = 0.0, k_d = 0.0, drag_comp = 0.0, yaw_rate_limit_rps = 0.0;
  double bias_torque = 0.0;
};

// One identified parameter; for the DF estimates lower95 = upper95 = value.
struct ParameterEstimate {
  double value = 0.0, std_error = 0.0, lower95 = 0.0, upper95 = 0.0;
};

// One estimate of I_r r' = -k_rr r|r| - k_r r + n^2 delta + tau* (units as on the wire).
struct ModelEstimate {
  bool available = false;
  std::string reason;  // why not available, or why no gains could be designed
  bool has_intervals = false;
  ParameterEstimate inertia, quadratic_drag, linear_drag, bias_torque;
  bool designable = false;
  Gains gains;  // designed from it, when designable
};

// How well the refined model reproduces the experiment.
struct FitQuality {
  std::uint32_t samples = 0;
  double nrmse = 0.0;
  bool residuals_white = false;
  double effective_samples = 0.0;
  bool linear_drag_included = false;
  bool poor = false;
  std::uint32_t iterations = 0;
  std::string warning;
};

// The predicted 30 deg step of the loop with the proposed gains and one estimator.
struct StepPrediction {
  bool stable = false;
  bool nominal = false;    // G_m's own figures, the loop not simulated
  double overshoot = 0.0;  // fraction
  double first_max_s = 0.0, settling_s = 0.0;
  double first_max_ratio = 0.0;  // first_max_s / G_m's
  std::string warning;
  // The overshoot over the model's 95 % intervals (the refined estimate), when there are
  // intervals: the figure a validation step is judged on, with the rise.
  bool band_from_intervals = false;
  double overshoot_low = 0.0, overshoot_high = 0.0;
};

struct Proposal {
  std::uint32_t proposal_id = 0, experiment_id = 0;
  ModelMethod method = ModelMethod::kPaperDf;  // the estimate `gains` were designed from
  double inertia = 0.0, quadratic_drag = 0.0, linear_drag = 0.0, bias_torque = 0.0;
  double omega_rps = 0.0;
  Gains gains;
  double design_frequency_rps = 0.0;
  double predicted_overshoot = 0.0, predicted_first_max_s = 0.0, predicted_settling_s = 0.0;
  ProposalState state = ProposalState::kPending;
  std::array<ModelEstimate, kModelMethods> estimates;  // indexed by ModelMethod
  FitQuality fit;                                      // of the refined estimate
  StepPrediction predicted_eb, predicted_kf;

  const ModelEstimate& estimate(ModelMethod m) const {
    return estimates[static_cast<std::size_t>(m)];
  }
};

// A validation step on the gains in force: a heading step judged against the prediction.
enum class ValidationState { kNone, kRunning, kInside, kOutside, kAborted, kUnmeasured };

struct Validation {
  std::uint32_t validation_id = 0;
  ValidationState state = ValidationState::kNone;
  double step_rad = 0.0;  // signed
  double duration_s = 0.0;
  std::string summary;  // the agent's one line: figures, bands, verdict
  std::string reason;   // why aborted or not measured
};

struct ActiveGains {
  Gains gains;
  std::uint32_t source_proposal_id = 0;  // 0: from the agent's configuration
  Validation validation;                 // of these gains, the running or the last one
};

struct Ack {
  std::uint64_t command_id = 0;
  std::string sender;
  std::uint64_t session = 0;
  CommandKind kind = CommandKind::kIdle;
  AckResult result = AckResult::kRejected;
  std::string reason;
};

struct AgentStatus {
  std::string version;
  double uptime_s = 0.0;
  bool compass_healthy = false;
  bool simulated = false;
  double speed_factor = 1.0;
  std::uint64_t overruns = 0;
  std::uint64_t commands_dropped = 0;
  std::string warning;  // the agent's newest standing problem; empty if none
  // The real devices, one line each: "compass nmea_serial /dev/ttyUSB0 4800: up, 1234 ok,
  // 0 bad checksum, 2 unparsable, 0 reconnects"; empty on the simulated vessel.
  std::vector<std::string> devices;
};

// What the agent accepts (helmtune/limits, latched): the defaults a 0 in START_EXPERIMENT
// stands for and the ranges the agent checks. Bounds are inclusive except relay_min_rad and
// hysteresis_max_rad, which a value must exceed and stay below.
struct AgentLimits {
  double rudder_max_rad = 0.0;  // also the manual rudder's limit
  double safety_band_rad = 0.0;
  double relay_default_rad = 0.0, relay_min_rad = 0.0, relay_max_rad = 0.0;
  double hysteresis_default_rad = 0.0, hysteresis_min_rad = 0.0, hysteresis_max_rad = 0.0;
  std::uint32_t half_periods_default = 0, half_periods_min = 0, half_periods_max = 0;
  double time_limit_default_s = 0.0, time_limit_min_s = 0.0, time_limit_max_s = 0.0;
  double validation_step_rad = 0.0;  // VALIDATE_STEP's step when none is given
  double ground_link_timeout_s = 0.0;
  std::string manual_link_loss;  // "continue", "heading_hold", "idle"
  std::string heading_hold_link_loss;
  double control_rate_hz = 0.0;
  double compass_stale_s = 0.0;
  double command_max_age_s = 0.0;  // older commands are refused as EXPIRED
  double telemetry_rate_hz = 0.0;  // on the link; seq counts every control step
};

// What the agent logged for operators (helmtune/event).
struct AgentEvent {
  double loop_time_s = 0.0;
  EventLevel level = EventLevel::kInfo;
  std::string source;  // "autopilot", "commands", ...
  std::string text;
};

// ---- Output: commands to send ---------------------------------------------------------

struct CommandOut {
  std::string vehicle_id;
  std::uint64_t command_id = 0;  // 1, 2, ... in the station's session
  CommandKind kind = CommandKind::kIdle;
  double heading_rad = 0.0;       // SET_HEADING, [0, 2 pi); VALIDATE_STEP: 0 = configured
  double rudder_rad = 0.0;        // MANUAL_RUDDER
  std::uint32_t proposal_id = 0;  // APPROVE / REJECT / CHOOSE_MODEL
  Estimator estimator = Estimator::kKalman;
  ModelMethod model_method = ModelMethod::kRefined;  // CHOOSE_MODEL
  double relay_rudder_rad = 0.0;                     // START_EXPERIMENT; 0: the agent's default
  double hysteresis_rad = 0.0;
  std::uint32_t half_periods_required = 0;
  double time_limit_s = 0.0;
};

// A ground-contact heartbeat to send (helmtune/heartbeat).
struct HeartbeatOut {
  std::string vehicle_id;
};

// ---- Output: the screen ---------------------------------------------------------------

enum class Severity { kNormal, kGood, kWarning, kAlarm };
enum class LinkState { kNoData, kOk, kStale, kLost };
// How a link state is shown: OK good, STALE warning, LOST alarm, no data yet normal.
Severity link_severity(LinkState link);

// Heading chart: a heading, b reference [deg], both continuous (unwrapped: no jump at the
// 0/360 crossing, a turn of 400 deg reads 400 deg); label them modulo 360. band: the relay's
// hysteresis x_a [deg] while an experiment runs (the relay switches at b +- band), else 0.
// Rudder chart: a the command [deg], b 0, band 0.
struct ChartPoint {
  double t_s = 0.0;  // local receive time
  double a = 0.0, b = 0.0;
  double band = 0.0;
};

// One line of the event log. Repeats of the same event (the same fold key in a row) are
// folded into one line: the newest text and time, shown with "x 12".
struct Event {
  double t_s = 0.0;  // local time it happened (the newest of the repeats)
  Severity severity = Severity::kNormal;
  std::string text;  // full, never cut: the detail view shows all of it
  std::uint32_t repeats = 1;
  std::optional<double> agent_t_s;  // the agent's loop time then, when known
  std::string fold_key;             // events with equal keys in a row fold; empty: the text
};

// A standing alarm, shown in one style in the header: LINK LOST, FAILSAFE, COMPASS STALE,
// RUDDER FAULT, VALIDATION OUTSIDE, AGENT STOPPED.
struct Alarm {
  std::string name;    // "LINK LOST": what rings the bell when it appears
  std::string detail;  // "12 s": running figures, shown after the name
  Severity severity = Severity::kAlarm;
};

// The event log's filter: everything, warnings and alarms, alarms only.
enum class EventFilter { kAll, kWarnings, kAlarms };
const char* to_string(EventFilter f);  // "all", "warnings", "alarms"

struct GainRow {
  std::string name;  // "K_I", "K_P", "K_D", "k_rr comp", "|r| limit", "tau*"
  std::string unit;  // "V rad/(rad s)", ..., "deg/s"
  double active = 0.0;
  std::optional<double> proposed;  // when a proposal is pending
  std::optional<double> change_percent;
};

// One of the three model estimates as shown: figures formatted for the screen.
struct EstimateView {
  ModelMethod method = ModelMethod::kPaperDf;
  std::string name;   // "PAPER DF", "CORRECTED DF", "REFINED"
  std::string label;  // short column title: "paper", "corr", "refined"
  bool available = false, designable = false;
  bool current = false;  // the proposed gains came from it
  bool has_intervals = false;
  // "286 [281-291]" with the 95 % interval, "345" without, "-" when not available.
  std::string inertia, quadratic_drag, linear_drag, bias_torque;
  std::string k_i, k_p, k_d;  // gains designed from it; "-" when not designable
  std::string reason;         // why not available or not designable; else empty
};

// The refined fit's verdict.
struct FitView {
  bool available = false;  // the refined estimate exists
  std::string nrmse;       // "0.061"
  std::string residuals;   // "white" / "coloured"
  std::string effective;   // "812/1200": effective of all samples
  bool linear_drag_included = false;
  bool poor = false;  // shown as POOR
  std::string warning;
  Severity severity = Severity::kNormal;  // warning when poor, good when it passed
};

// The predicted 30 deg step with one estimator.
struct StepView {
  std::string estimator;  // "KF" / "EB"
  bool in_use = false;    // the estimator of the newest telemetry
  bool stable = false;    // false: shown as UNSTABLE
  bool nominal = false;   // G_m's own figures, not a simulation of the loop
  std::string overshoot;  // "0.75%"
  std::string first_max;  // "14.7s"
  std::string ratio;      // "1.00": first maximum / G_m's
  std::string settling;   // "20.1s"
  std::string band;       // "0.12-0.51%": overshoot over the intervals, or empty
  std::string warning;
  Severity severity = Severity::kNormal;  // warning when the one in use is unstable or warns
};

// The proposal's models: shown beside the gains, and in the model choice overlay.
struct ModelPanel {
  std::string method;  // "REFINED": where the proposed gains came from
  std::array<EstimateView, kModelMethods> estimates;  // indexed by ModelMethod
  FitView fit;
  std::array<StepView, 2> steps;  // KF, EB
  std::string omega;              // identified 2 pi / T [rad/s], "0.534"
  std::string design_omega;       // the Bessel design frequency [rad/s]
  // Shown prominently (warning severity) before approval: a poor refined fit, the loop
  // predicted unstable (or with a warning) with the estimator in use.
  std::vector<std::string> warnings;
};

enum class Overlay {
  kNone,
  kHelp,
  kConfirmApprove,  // shows the gains diff and the proposal id; 'y' sends, anything else cancels
  kConfirmReject,
  kConfirmQuit,      // only while an experiment runs
  kHeadingForm,      // type degrees, Enter sends, Esc cancels
  kManualForm,       // type rudder degrees
  kExperimentForm,   // fields prefilled from the defaults; Up/Down select, type to edit
  kVehiclePicker,    // Up/Down select, Enter picks
  kChooseModel,      // the pending proposal designed from another model: 1-3 or Up/Down, Enter
  kConfirmRevert,    // back to the gains before the last approval; 'y' sends
  kConfirmValidate,  // a validation step on the gains in force; 'y' sends
  kConfirmCommand,   // a mode-changing command (IDLE, estimator switch, ...); 'y' sends
  kEventDetail,      // the selected event's full text; Up/Down older/newer, Esc closes
};

struct FormField {
  std::string label;  // "relay [deg]"
  std::string text;   // what is typed
  bool selected = false;
};

// One key of the main screen's legend; unavailable: the agent would refuse it now (shown
// dimmed; pressing it says why).
struct KeyHint {
  std::string key;    // "h", "x"
  std::string label;  // "heading", "ABORT"
  bool available = true;
};

struct VehicleRow {
  std::string vehicle_id;
  LinkState link = LinkState::kNoData;
  double age_s = 0.0;
  std::string mode;
  bool selected = false;                  // cursor
  bool current = false;                   // the one the screen shows
  bool experiment = false;                // SELF_OSCILLATION
  std::uint32_t proposal_waiting = 0;     // id of a pending proposal; 0: none
  Severity severity = Severity::kNormal;  // the row's worst: link, mode, a waiting proposal
};

struct Screen {
  // Header
  std::string vehicle_id;  // empty until a vehicle is seen
  // Standing alarms, most severe first, and how many alarms have been raised so far: the
  // front end rings the bell or flashes once each time the count grows.
  std::vector<Alarm> alarms;
  std::uint64_t alarms_raised = 0;
  std::string proposal_flag;  // "PROPOSAL #3 WAITING" while one waits for a decision
  // Old values: the link is LOST or the agent has stopped. The panels show their values
  // dimmed, with values_age_s; stale_reason says why ("LINK LOST", "AGENT STOPPED").
  bool stale = false;
  double values_age_s = 0.0;
  std::string stale_reason;
  // The agent's own clock when it runs faster (or slower) than real time: shown beside the
  // wall clock, and beside each event's time.
  bool show_agent_time = false;
  double agent_time_s = 0.0;  // the agent's loop time now (extrapolated)
  double speed_factor = 1.0;
  std::string mode;                            // "HEADING_HOLD", or "NO DATA"
  Severity mode_severity = Severity::kNormal;  // failsafe alarm, experiment warning, ...
  LinkState link = LinkState::kNoData;
  Severity link_severity = Severity::kNormal;  // OK good, STALE warning, LOST alarm
  double link_age_s = 0.0;                     // since the last telemetry
  double loss_percent = 0.0;                   // telemetry lost over the last 100 expected samples
  bool recording = false;
  bool replay = false;
  bool read_only = false;  // a viewer: VIEW ONLY in the header

  // Heading [deg]: 0-360 display, wrapped signed error
  bool have_telemetry = false;
  double heading_deg = 0.0, reference_deg = 0.0, error_deg = 0.0, yaw_rate_dps = 0.0;
  std::vector<ChartPoint> heading_chart;  // oldest first, last chart_window_s
  // Rudder [deg]
  double rudder_deg = 0.0, rudder_max_deg = 0.0;
  std::vector<ChartPoint> rudder_chart;
  std::string estimator;  // "EB" / "KF"
  double compass_age_s = 0.0;
  // Relay
  std::string relay_state;  // "OFF", "HIGH", "LOW"
  double relay_output_deg = 0.0, relay_input_deg = 0.0, relay_hysteresis_deg = 0.0;

  // Identification
  bool have_identification = false;
  Identification identification;  // as received
  std::string phase;              // "COLLECTING", ...
  double progress = 0.0;          // collected / required, 0..1
  Severity phase_severity = Severity::kNormal;

  // Gains
  std::vector<GainRow> gains;        // active beside proposed, with the change in percent
  std::optional<Proposal> proposal;  // the pending one (or the latest, with its state)
  std::optional<ModelPanel> model;   // with the proposal
  std::string proposal_status;       // "PENDING", "PENDING  replaces #3", "SUPERSEDED", ...
  Severity proposal_severity = Severity::kNormal;  // pending: warning, approved: good
  bool proposal_decidable = false;                 // 'a', 'r' and 'c' act on it
  std::uint32_t active_source_proposal_id = 0;
  bool have_active_gains = false;
  // The validation of the gains in force: "VALIDATING +30 deg, 60 s", "VALIDATED inside
  // the band", "OUTSIDE the band: u reverts", ...; empty when none. offer_revert: outside.
  std::string validation;
  std::string validation_detail;  // the agent's summary or reason
  Severity validation_severity = Severity::kNormal;
  bool offer_revert = false;

  // Agent health (1 Hz), when received
  std::optional<AgentStatus> status;
  // What the current vehicle's agent accepts, once received
  std::optional<AgentLimits> limits;
  // The current vehicle's last agent events (oldest first), and the newest warning or error
  // among them (or the agent's standing warning), shown prominently.
  std::vector<AgentEvent> agent_events;
  std::string agent_alert;
  Severity agent_alert_severity = Severity::kNormal;
  std::string devices;  // the devices' lines joined, for the status line

  // The event log, filtered and folded, oldest first. Without a selection the front end shows
  // the newest lines that fit; with one, a window that holds the selected line, highlighted.
  std::vector<Event> events;
  std::optional<std::size_t> event_selected;  // index into events
  EventFilter event_filter = EventFilter::kAll;
  std::size_t events_hidden = 0;  // left out by the filter

  // Interaction
  Overlay overlay = Overlay::kNone;
  std::string prompt;                        // text of the overlay's question or form title
  std::vector<std::string> overlay_lines;    // diff lines, help lines...
  std::vector<Severity> overlay_severities;  // one per overlay line
  std::size_t overlay_scroll = 0;            // the first overlay line shown (help: Up/Down scroll)
  std::size_t model_cursor = 0;              // kChooseModel: the highlighted estimate (ModelMethod)
  std::vector<FormField> form;
  std::vector<VehicleRow> vehicles;
  std::string pending;        // "approval of proposal 3 sent, waiting for the agent"
  std::string footer;         // key legend (available keys only)
  std::vector<KeyHint> keys;  // the main screen's keys, available or not
};

struct ViewModelConfig {
  std::string sender = "ground";  // the station's name in commands and acks
  std::uint64_t session = 1;      // drawn at random when the station starts
  double stale_after_s = 0.5;     // telemetry older than this: STALE
  double lost_after_s = 3.0;      // older than this: LOST
  double chart_window_s = 180.0;
  std::size_t max_events = 200;
  bool replay = false;  // commands disabled, the screen says REPLAY
  // Not empty: this station only watches (a viewer identity), and this says why; every
  // command key is unavailable with it, and no heartbeat is sent.
  std::string read_only;
  bool recording = false;
  // The experiment form's prefill (from the agent's configuration file).
  double relay_deg = 25.0, hysteresis_deg = 10.0, time_limit_s = 300.0;
  int half_periods = 5;
  // The first command_id of the session. A restarted station draws a new session, so the
  // agent never takes its commands for repeats of the previous run's.
  std::uint64_t first_command_id = 1;
  std::size_t agent_events_kept = 8;  // per vehicle
};

// Key codes: printable ASCII as is, plus these.
inline constexpr int kKeyEnter = 10;
inline constexpr int kKeyEscape = 27;
inline constexpr int kKeyBackspace = 127;
inline constexpr int kKeyUp = 0x101;
inline constexpr int kKeyDown = 0x102;
inline constexpr int kKeyTab = 9;
inline constexpr int kKeyPageUp = 0x103;
inline constexpr int kKeyPageDown = 0x104;
inline constexpr int kKeyHome = 0x105;
inline constexpr int kKeyEnd = 0x106;

class ViewModel {
 public:
  explicit ViewModel(ViewModelConfig config);

  // Inputs; `now_s` is the local monotonic time of receipt. The first vehicle seen becomes
  // the current one; others appear in the vehicle picker.
  void on_telemetry(const std::string& vehicle, const Telemetry& t, double now_s);
  void on_identification(const std::string& vehicle, const Identification& s, double now_s);
  void on_proposal(const std::string& vehicle, const Proposal& p, double now_s);
  void on_active_gains(const std::string& vehicle, const ActiveGains& g, double now_s);
  // Acks of other stations and sessions are ignored.
  void on_ack(const std::string& vehicle, const Ack& a, double now_s);
  void on_status(const std::string& vehicle, const AgentStatus& s, double now_s);
  void on_limits(const std::string& vehicle, const AgentLimits& l, double now_s);
  void on_agent_event(const std::string& vehicle, const AgentEvent& e, double now_s);
  // Replay: a command as recorded (by this or another station); with its acks, which a
  // replay shows whoever sent them, it goes into the event log.
  void on_recorded_command(const std::string& vehicle, const std::string& sender,
                           const CommandOut& c, double now_s);
  // The station gave up resending this command without an answer: not delivered.
  void on_not_delivered(std::uint64_t command_id, double now_s);
  // How many telemetry writers the station's reader has matched. Falling to 0 from more
  // while a vehicle's telemetry is fresh means its agent has left (a clean exit unmatches at
  // once): its values are stale and AGENT STOPPED is an alarm until telemetry comes again.
  // Falling to 0 after the link was LOST is the lease running out: still LINK LOST.
  void on_telemetry_writers(int count, double now_s);
  // An event of the front end (recorder, replay): it joins the one event log.
  void on_local_event(double now_s, Severity severity, std::string text);

  // One key press; returns the commands to send now (none, or one). Never sends in replay.
  std::vector<CommandOut> on_key(int key, double now_s);
  // When due (every 1 s), a heartbeat for every vehicle seen, the current one first: looking
  // at one vehicle never lets another's ground-link watchdog fire. Else nothing.
  std::vector<HeartbeatOut> heartbeats(double now_s);

  Screen screen(double now_s) const;
  bool quit_requested() const { return quit_; }
  const std::string& current_vehicle() const { return current_; }

 private:
  struct VehicleState {
    bool have_telemetry = false;
    Telemetry telemetry;
    double telemetry_s = 0.0;  // local time of the last telemetry
    std::deque<ChartPoint> heading_chart, rudder_chart;
    std::deque<bool> seq_lost;  // last 100 expected samples, true: lost
    std::size_t lost_count = 0;
    bool link_lost_reported = false;
    bool have_identification = false;
    Identification identification;
    std::optional<Proposal> proposal;
    // A CHOOSE_MODEL sent for this proposal id and not answered yet, and when.
    std::optional<std::uint32_t> choice_for;
    double choice_sent_s = 0.0;
    std::optional<std::uint32_t> superseded;  // the agent accepted a model choice for it
    std::optional<std::uint32_t> replaced;    // the shown proposal replaced this one
    bool have_active_gains = false;
    ActiveGains active_gains;
    std::optional<AgentStatus> status;
    std::optional<AgentLimits> limits;
    std::deque<AgentEvent> agent_events;
    std::optional<AgentEvent> alert;     // newest warning or error
    double status_s = 0.0;               // local time of the last status
    bool agent_gone = false;             // its telemetry writer left (on_telemetry_writers)
    double unwrapped_heading_deg = 0.0;  // the heading chart's continuous heading
  };
  struct SentCommand {
    std::string vehicle;
    CommandKind kind = CommandKind::kIdle;
    std::string what;    // "approval of proposal 3"
    std::string detail;  // "3", shown after the kind in ack events
    std::uint32_t proposal_id = 0;
  };

  VehicleState& vehicle_state(const std::string& vehicle, double now_s);
  const VehicleState* current_state() const;
  LinkState link_state(const VehicleState& v, double now_s) const;
  void check_links(double now_s);
  void count_seq(VehicleState& v, std::uint32_t seq);  // loss bookkeeping
  void add_event(double now_s, Severity severity, std::string text, std::string fold_key = {});
  std::optional<double> agent_time(const VehicleState& v, double now_s) const;
  std::vector<std::size_t> shown_events() const;  // indices into events_ that pass the filter
  bool log_key(int key);                          // true: the key moved the log
  void open_event_detail();
  void event_detail_key(int key);
  std::vector<Alarm> alarms(const VehicleState* v, double now_s) const;
  std::string prefix(const std::string& vehicle) const;
  bool experiment_running() const;
  std::vector<GainRow> gain_rows(const VehicleState* v) const;

  std::vector<CommandOut> main_key(int key, double now_s);
  std::vector<CommandOut> form_key(int key, double now_s);
  std::vector<CommandOut> confirm_key(int key, double now_s);
  // A command that asks first: the question, then 'y' sends it as prepared.
  void ask_before(CommandOut command, std::string what, std::string detail, std::string question);
  std::vector<CommandOut> confirm_command_key(int key, double now_s);
  // Why the agent would refuse this key's action now (empty: it would not).
  std::string unavailable(int key) const;
  void picker_key(int key, double now_s);
  void help_key(int key);
  void open_revert(double now_s);
  void open_validate(double now_s);
  std::vector<CommandOut> validate_key(int key, double now_s);
  std::vector<CommandOut> answer_about_gains(int key, double now_s, CommandKind kind,
                                             const std::string& what_of);
  std::vector<CommandOut> revert_key(int key, double now_s);
  std::vector<CommandOut> choose_key(int key, double now_s);
  std::string not_decidable(const VehicleState& v, double now_s) const;  // empty: decidable
  void open_choose(double now_s);
  std::vector<CommandOut> choose(std::size_t index, double now_s);
  void add_overlay_line(std::string text, Severity severity = Severity::kNormal);
  bool commands_allowed(double now_s);
  void open_form(Overlay overlay, std::string title, std::vector<FormField> fields);
  void open_confirm(Overlay overlay, double now_s);
  void close_overlay();
  std::vector<CommandOut> submit_form(double now_s);
  void open_experiment_form();
  std::vector<CommandOut> send(CommandOut command, std::string what, std::string detail,
                               double now_s);

  ViewModelConfig config_;
  std::string current_;
  bool quit_ = false;
  std::map<std::string, VehicleState> vehicles_;
  std::deque<Event> events_;
  std::uint64_t events_dropped_ = 0;             // popped from the front: events_[i] is number
                                                 // events_dropped_ + i of the session
  std::optional<std::uint64_t> selected_event_;  // that number; none: follow the newest
  EventFilter filter_ = EventFilter::kAll;
  // Alarms already counted (by text), and how many were raised: the bell rings on a new one.
  mutable std::vector<std::string> raised_alarms_;
  mutable std::uint64_t alarms_raised_ = 0;

  Overlay overlay_ = Overlay::kNone;
  std::string title_;  // the overlay's prompt when there is no error
  std::string prompt_;
  std::vector<std::string> overlay_lines_;
  std::vector<Severity> overlay_severities_;
  std::size_t model_cursor_ = 0;
  std::size_t overlay_scroll_ = 0;
  std::vector<FormField> form_;
  std::size_t form_index_ = 0;
  std::size_t picker_index_ = 0;
  std::string confirm_vehicle_;  // captured when a confirmation opens
  std::uint32_t confirm_proposal_id_ = 0;
  struct AskedCommand {
    CommandOut command;
    std::string what, detail;
  };
  std::optional<AskedCommand> asked_;              // kConfirmCommand's command
  std::vector<std::string> last_experiment_form_;  // the last start sent, as typed
  std::string experiment_refusal_;                 // the agent's reason, until 'e' shows it
  bool keep_experiment_form_ = false;              // refused: 'e' prefills the typed values

  std::uint64_t next_command_id_ = 1;
  std::map<std::uint64_t, SentCommand> sent_;  // awaiting their ack, oldest first
  std::optional<std::uint64_t> pending_id_;
  double pending_since_s_ = 0.0;
  std::optional<double> last_heartbeat_s_;
  int telemetry_writers_ = 0;
  // Replay: the recorded commands and acks shown, by (kind, sender, command_id); bounded.
  struct SeenIds {
    bool insert(std::tuple<std::string, std::string, std::uint64_t> key);
    std::set<std::tuple<std::string, std::string, std::uint64_t>> keys;
    std::deque<std::tuple<std::string, std::string, std::uint64_t>> order;
  };
  SeenIds replay_seen_;
};

}  // namespace helmtune::ground
