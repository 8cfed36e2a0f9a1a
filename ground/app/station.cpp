#include "station.hpp"

#include "helmtune/transport/vehicle_check.hpp"

#include <optional>
#include <utility>

#include "dds_adapter.hpp"
#include "front_end.hpp"
#include "screen_draw.hpp"
#include "terminal.hpp"

namespace helmtune::ground {
namespace {

ViewModelConfig with_recording(ViewModelConfig config, bool recording) {
  config.recording = recording;
  return config;
}

transport::NodeOptions make_node(const StationOptions& options, const ViewModelConfig& config) {
  transport::NodeOptions node = options.network;
  node.domain_id = options.domain_id;
  node.name = "helmtune-ground";
  if (config.read_only.empty()) {
    transport::set_station_role(node, config.sender);
  } else {
    transport::set_viewer_role(node);
  }
  return node;
}

}  // namespace

Station::Station(const StationOptions& options, ViewModelConfig config,
                 std::unique_ptr<recording::Recorder> recorder)
    : sender_(config.sender),
      session_(config.session),
      preselect_(options.vehicle),
      window_s_(config.chart_window_s),
      bell_(options.bell),
      node_(make_node(options, config)),
      telemetry_(node_, transport::from_its_vehicle<msg::Telemetry>()),
      identification_(node_, transport::from_its_vehicle<msg::IdentificationStatus>()),
      proposals_(node_, transport::from_its_vehicle<msg::GainsProposal>()),
      gains_(node_, transport::from_its_vehicle<msg::ActiveGains>()),
      acks_(node_, transport::from_its_vehicle<msg::CommandAck>()),
      status_(node_, transport::from_its_vehicle<msg::AgentStatus>()),
      events_r_(node_, transport::from_its_vehicle<msg::AgentEvent>()),
      limits_(node_, transport::from_its_vehicle<msg::AgentLimits>()),
      recorder_(std::move(recorder)),
      vm_(with_recording(config, recorder_ != nullptr)) {
  if (config.read_only.empty()) {
    commands_.emplace(node_);
    heartbeats_.emplace(node_);
  }
}

template <typename T>
void Station::record(const T& m) {
  if (recorder_) recorder_->record(m, unix_ns());
}

// At its arrival, with its writer's time as publish time.
template <typename T>
void Station::record(const T& m, const transport::detail::Received<T>& r) {
  if (recorder_) recorder_->record(m, r.received_ns, r.sent_ns);
}

void Station::write(const msg::Command& command) {
  if (!commands_) return;
  commands_->write(command);
  record(command);
}

int Station::run() {
  Terminal terminal;
  auto next_frame = Clock::now();
  while (!stop_requested() && !vm_.quit_requested()) {
    const double now = mono_s();
    drain(now);
    read_keys(terminal, now);
    for (const HeartbeatOut& beat : vm_.heartbeats(now)) {
      const msg::Heartbeat m = to_msg(beat, sender_, session_, mono_ns());
      if (heartbeats_) heartbeats_->write(m);
      record(m);
    }
    resend(now);
    vm_.on_telemetry_writers(telemetry_.matched_writers(), now);
    check_recorder(now);
    check_refusals(now);
    Screen s = vm_.screen(now);
    if (recorder_) s.recording = recording_;
    DrawContext ctx;
    ctx.color = terminal.color();
    ctx.now_s = now;
    ctx.chart_window_s = window_s_;
    ctx.wall_minus_mono_s = wall_minus_mono_s();
    ctx.clock = clock_text();
    ctx.bell = bell_;
    draw_screen(s, ctx);
    wait_for_next_frame(next_frame);
  }
  if (recorder_) recorder_->close();
  return 0;
}

// REC follows the recorder; why it stopped becomes an event, once.
void Station::check_recorder(double now) {
  if (!recorder_) return;
  const recording::RecorderStatus status = recorder_->status();
  recording_ = status.recording;
  if (!status.warning.empty() && status.warning != recorder_warning_) {
    vm_.on_local_event(now, Severity::kAlarm, status.warning);
  }
  recorder_warning_ = status.warning;
  // Files the total-size cap (--record-max-mb) deleted.
  for (const std::string& notice : recorder_->take_notices()) {
    vm_.on_local_event(now, Severity::kNormal, notice);
  }
}

// Samples that named a vehicle but came from another vehicle's writer (vehicle_check.hpp): an
// alarm when there are new ones, at most one every kRefusalEventPeriod_s, so that an impostor
// is seen without flooding the log.
void Station::check_refusals(double now) {
  if (now < next_refusal_event_s_) return;  // not summed on the frames between alarms
  transport::SenderRefusals total;
  transport::add_refusals(total, telemetry_);
  transport::add_refusals(total, identification_);
  transport::add_refusals(total, proposals_);
  transport::add_refusals(total, gains_);
  transport::add_refusals(total, acks_);
  transport::add_refusals(total, status_);
  transport::add_refusals(total, events_r_);
  transport::add_refusals(total, limits_);
  if (total.count <= refusals_reported_) return;
  const std::uint64_t count = total.count - refusals_reported_;
  vm_.on_local_event(now, Severity::kAlarm,
                     "refused " + std::to_string(count) + (count == 1 ? " sample" : " samples") +
                         " not from their vehicle's own writers (last: " + total.last + ")");
  refusals_reported_ = total.count;
  next_refusal_event_s_ = now + kRefusalEventPeriod_s;
}

// Until the preselected vehicle has been seen, other vehicles are held back so that it
// becomes the view-model's first, current vehicle.
bool Station::admit(const std::string& vehicle) {
  if (preselect_seen_ || preselect_.empty()) return true;
  if (vehicle != preselect_) return false;
  preselect_seen_ = true;
  return true;
}

// Everything received is recorded, also what the screen does not show.
void Station::drain(double now) {
  for (const auto& r : telemetry_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    if (admit(m.vehicle_id())) vm_.on_telemetry(m.vehicle_id(), from_msg(m), now);
  }
  for (const auto& r : identification_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    if (admit(m.vehicle_id())) vm_.on_identification(m.vehicle_id(), from_msg(m), now);
  }
  for (const auto& r : proposals_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    if (admit(m.vehicle_id())) vm_.on_proposal(m.vehicle_id(), from_msg(m), now);
  }
  for (const auto& r : gains_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    if (admit(m.vehicle_id())) vm_.on_active_gains(m.vehicle_id(), from_msg(m), now);
  }
  for (const auto& r : status_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    if (admit(m.vehicle_id())) vm_.on_status(m.vehicle_id(), from_msg(m), now);
  }
  for (const auto& r : limits_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    if (!admit(m.vehicle_id())) continue;
    vm_.on_limits(m.vehicle_id(), from_msg(m), now);
    // Resending beyond the agent's command age limit is useless: it refuses the command as
    // expired; the station says "not delivered" at that age instead.
    if (m.command_max_age_s() > 0.0) resender_.set_resend_for_s(m.command_max_age_s());
  }
  for (const auto& r : events_r_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    if (admit(m.vehicle_id())) vm_.on_agent_event(m.vehicle_id(), from_msg(m), now);
  }
  for (const auto& r : acks_.take_all_received()) {
    const auto& m = r.sample;
    record(m, r);
    // Answers to other stations, or to this station's previous run.
    if (m.sender() != sender_ || m.session() != session_) continue;
    // A resent command is acknowledged again: the view-model hears of it once.
    if (!resender_.on_ack(m.command_id())) continue;
    vm_.on_ack(m.vehicle_id(), from_msg(m), now);
  }
}

void Station::read_keys(const Terminal& terminal, double now) {
  for (std::optional<int> ch = terminal.read_key(); ch; ch = terminal.read_key()) {
    const std::optional<int> key = map_key(*ch);
    if (!key) continue;  // KEY_RESIZE included: the next frame is drawn at the new size
    for (const CommandOut& c : vm_.on_key(*key, now)) send(c, now);
  }
}

void Station::send(const CommandOut& c, double now) {
  msg::Command command = to_msg(c, sender_, session_, mono_ns());
  write(command);
  resender_.on_sent(c.command_id, std::move(command), now);
}

// The same command_id and stamp: the agent executes a resent command once.
void Station::resend(double now) {
  for (const msg::Command& command : resender_.due(now)) write(command);
  for (std::uint64_t id : resender_.take_given_up()) vm_.on_not_delivered(id, now);
}

}  // namespace helmtune::ground
