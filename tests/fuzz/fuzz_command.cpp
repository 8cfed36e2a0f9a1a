// Fuzz target: commands and heartbeats from the link, as the agent takes them: msg::Command
// decoded field by field from the bytes, from_msg(), then the supervisor's step on the
// simulated vessel (the setup of tests/onboard/agent/supervisor_test.cpp), several commands per
// input interleaved with control steps, saves and identification answers.
//
// Input: byte 0 picks the starting state (low 7 bits mod 5: idle, heading hold, experiment
// running, proposal pending, approved gains settled on a heading) and whether the input ends
// with the safe stop (bit 7), then operations until the bytes run out (64 at most):
//   0-3  a command: vehicle_id, sender, session, command_id, stamp, kind, values (strings of
//        bounded length, doubles including NaN and infinities, enums including values
//        beyond the IDL's), queued for the next step, or refused by from_msg()
//   4    control steps (1 to 16), with or without the ground station's heartbeats
//   5    a heartbeat with fuzzed identity and stamp
//   6    answer the store (save or revert done, or failed)
//   7    a long run (up to 255 steps) without heartbeats: the ground-link watchdog
//
// Traps (__builtin_trap) when the rudder command is not finite or beyond the configured
// limit, when the gains in force change other than by the store's answer to an approval of
// a pending proposal (or to a revert), or when a reply answers a command never sent.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "dds_adapter.hpp"
#include "helmtune/agent/supervisor.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"
#include "helmtune/tuning.hpp"
#include "helmtune/vessel_sim.hpp"

namespace {

using namespace helmtune;
using namespace helmtune::agent;

constexpr double kDt_s = 0.125;
const char* const kVehicle = "charlie";
const char* const kSenders[] = {"ground-1", "ground-2", "helmtune-ctl"};
constexpr std::uint64_t kSessions[] = {42, 7, 0xfffffffffffffffful};

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_command: %s: %s\n", what, detail.c_str());
  __builtin_trap();
}

// Reads the fuzz input front to back; past its end every read gives zeros.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  bool empty() const { return pos_ >= size_; }
  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() {
    const std::uint16_t lo = u8();
    return static_cast<std::uint16_t>(lo | u8() << 8);
  }
  std::uint32_t u32() {
    const std::uint32_t lo = u16();
    return lo | static_cast<std::uint32_t>(u16()) << 16;
  }
  std::uint64_t u64() {
    const std::uint64_t lo = u32();
    return lo | static_cast<std::uint64_t>(u32()) << 32;
  }
  // A double: special values, small scaled integers or any bit pattern.
  double f64() {
    switch (u8() & 15) {
      case 0:
        return 0.0;
      case 1:
        return -0.0;
      case 2:
        return std::numeric_limits<double>::quiet_NaN();
      case 3:
        return std::numeric_limits<double>::infinity();
      case 4:
        return -std::numeric_limits<double>::infinity();
      case 5:
        return std::numeric_limits<double>::denorm_min();
      case 6:
        return std::numeric_limits<double>::max();
      case 7:
        return std::numeric_limits<double>::lowest();
      case 8:
        return kPi;
      case 9:
        return 2.0 * kPi;
      case 10:
        return -0.5 * kPi;
      case 11:
        return static_cast<std::int16_t>(u16()) * 1e-3;
      case 12:
        return static_cast<std::int16_t>(u16()) * 1e-2;
      case 13:
        return static_cast<double>(u16());
      default: {
        const std::uint64_t bits = u64();
        double d;
        std::memcpy(&d, &bits, sizeof d);
        return d;
      }
    }
  }
  // A string of at most max_len bytes, any byte values.
  std::string str(std::size_t max_len) {
    const std::size_t n = u8() % (max_len + 1);
    std::string s;
    for (std::size_t i = 0; i < n && !empty(); ++i) s.push_back(static_cast<char>(u8()));
    return s;
  }
  // An enum's raw value: mostly in range, sometimes just beyond, sometimes anything.
  std::uint32_t enum_value(std::uint32_t count) {
    const std::uint8_t b = u8();
    if (b < 0xf0) return b % count;
    if (b < 0xfe) return count + (b & 3);
    return u32();
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

AgentConfig fuzz_config() {
  AgentConfig c;
  c.vehicle_id = kVehicle;
  c.autopilot = charlie_autopilot();
  c.simulation = charlie_vessel();
  c.simulation.rudder.rate_rps = deg_to_rad(1000.0);
  c.simulation.wave.torque_std = 0.0;
  c.safety.ground_link_timeout_s = 10.0;
  c.validation.settle_s = 5.0;
  return c;
}

bool same_gains(const HeadingGains& a, const HeadingGains& b) {
  return std::memcmp(&a.k_i, &b.k_i, sizeof a.k_i) == 0 &&
         std::memcmp(&a.k_p, &b.k_p, sizeof a.k_p) == 0 &&
         std::memcmp(&a.k_d, &b.k_d, sizeof a.k_d) == 0 &&
         std::memcmp(&a.drag_compensation, &b.drag_compensation, sizeof a.drag_compensation) == 0 &&
         std::memcmp(&a.yaw_rate_limit_rps, &b.yaw_rate_limit_rps, sizeof a.yaw_rate_limit_rps) ==
             0 &&
         std::memcmp(&a.bias_torque, &b.bias_torque, sizeof a.bias_torque) == 0;
}

// The identification of the setup's experiment: the same every time (the vessel is
// seeded and wave-free), so it is computed once per process.
struct CachedTuning {
  std::uint32_t experiment_id = 0;
  std::size_t record_samples = 0;
  double period_s = 0.0;
  ExperimentTuning tuning;
};
std::optional<CachedTuning>& tuning_cache() {
  static std::optional<CachedTuning> cache;
  return cache;
}

ExperimentTuning run_job(const TuningJob& j) {
  return tune_experiment(j.experiment_id, j.measurement, j.record, j.setup);
}

// The supervisor in closed loop with the simulated vessel, the store and the worker around
// it as the agent's main loop has them, and the invariants checked at every step.
class Boat {
 public:
  explicit Boat(const AgentConfig& c)
      : config_(c),
        sup_(c, std::nullopt),
        vessel_(c.simulation),
        configured_(c.autopilot.initial_gains) {
    in_force_.push_back(configured_);
    step();
  }

  const Supervisor& sup() const { return sup_; }
  double t() const { return t_; }
  double link_s() const { return t_ + link_lag_s_; }

  // One control step; `commands` and `heartbeats` arrive in it.
  StepOutput step(std::vector<CommandRequest> commands = {}, std::vector<Heartbeat> heartbeats = {},
                  std::uint64_t malformed = 0) {
    vessel_.advance(t_ - vessel_.time_s());
    StepInput in;
    in.now_s = t_;
    in.link_s = link_s();
    in.compass = vessel_.compass();
    in.propeller_n2 = vessel_.propeller_n2();
    in.commands = std::move(commands);
    in.heartbeats = std::move(heartbeats);
    in.commands_malformed = malformed;
    if (save_ready_) {
      in.save = std::exchange(save_ready_, std::nullopt);
    }
    if (tuning_ready_) {
      in.tuning = std::exchange(tuning_ready_, std::nullopt);
      in.tuning_interim = tuning_interim_;
    }
    for (const CommandRequest& c : in.commands) {
      sent_.insert({c.sender, c.session, c.command_id});
      if (c.kind == CommandKind::kApprove) approvals_sent_.insert(c.proposal_id);
      if (c.kind == CommandKind::kRevert) revert_sent_ = true;
    }
    const ActiveGainsRecord before = sup_.active_gains();
    const StepOutput out = sup_.step(in);
    check(in, out, before);
    vessel_.command_rudder(out.rudder_rad);
    if (out.gains_to_save) {
      pending_store_ = *out.gains_to_save;
      pending_revert_ = false;
    }
    if (out.gains_to_revert) {
      pending_store_ = *out.gains_to_revert;
      pending_revert_ = true;
    }
    if (out.tuning_to_run) job_ = *out.tuning_to_run;
    t_ += kDt_s;
    return out;
  }

  // The store answers the pending save or revert: ok, or failed.
  void answer_store(bool ok) {
    if (!pending_store_) return;
    SaveOutcome s;
    s.ok = ok;
    if (!ok) s.error = "disk full";
    if (ok && pending_revert_) {
      // Back one approval, or to the fallback (the configured gains) after the first.
      if (disk_.size() >= 2) {
        disk_.pop_back();
      } else {
        disk_ = {*pending_store_};
      }
      s.current = disk_.back();
    } else if (ok) {
      disk_.push_back(*pending_store_);
      s.current = disk_.back();
    }
    save_ready_ = std::move(s);
    pending_store_.reset();
  }
  bool store_pending() const { return pending_store_.has_value(); }

  // The worker answers the last job: from the cache when it is the setup's experiment,
  // else computed if `compute` (it is slow).
  void answer_job(bool compute) {
    if (!job_) return;
    const TuningJob& j = *job_;
    std::optional<CachedTuning>& cache = tuning_cache();
    const double period_s = j.measurement.time_high_s + j.measurement.time_low_s;
    const std::size_t samples = j.record.steps().size();
    if (!j.interim && cache && cache->experiment_id == j.experiment_id &&
        cache->record_samples == samples && cache->period_s == period_s) {
      tuning_ready_ = cache->tuning;
    } else if (compute || (!j.interim && !cache)) {
      tuning_ready_ = run_job(j);
      if (!j.interim && !cache)
        cache = CachedTuning{j.experiment_id, samples, period_s, *tuning_ready_};
    } else {
      job_.reset();
      return;
    }
    tuning_interim_ = j.interim;
    job_.reset();
  }
  bool job_pending() const { return job_.has_value(); }

  // The ground station's heartbeat.
  Heartbeat heartbeat() const {
    return Heartbeat{kSenders[0], kSessions[0], static_cast<std::int64_t>(link_s() * 1e9)};
  }
  void lag_link(double s) { link_lag_s_ += s; }

  // The safe stop, as when the agent exits.
  void stop() {
    std::optional<SaveOutcome> save = std::exchange(save_ready_, std::nullopt);
    const ActiveGainsRecord before = sup_.active_gains();
    const StepOutput out = sup_.stop("fuzz", save);
    if (out.rudder_rad != 0.0)
      fail("the safe stop does not centre the rudder", std::to_string(out.rudder_rad));
    check_gains(save.has_value(), before);
  }

 private:
  void check(const StepInput& in, const StepOutput& out, const ActiveGainsRecord& before) {
    const double max_rad = config_.autopilot.rudder_max_rad;
    if (!std::isfinite(out.rudder_rad) || std::abs(out.rudder_rad) > max_rad * (1.0 + 1e-12)) {
      fail("rudder command not finite or beyond the limit", std::to_string(out.rudder_rad));
    }
    for (const CommandReply& r : out.replies) {
      if (sent_.count({r.sender, r.session, r.command_id}) == 0) {
        fail("reply to a command never sent", r.sender + " " + std::to_string(r.command_id));
      }
      if (r.result != CommandResult::kAccepted && r.reason.empty()) {
        fail("refusal without a reason", std::string(to_string(r.kind)));
      }
    }
    // A proposal being approved was pending when an APPROVE of it arrived.
    if (const auto& p = sup_.proposal(); p && p->state == ProposalState::kApproving) {
      if (approvals_sent_.count(p->proposal_id) == 0) {
        fail("proposal being approved without an APPROVE", std::to_string(p->proposal_id));
      }
      approved_[p->proposal_id] = p->design().gains;
    }
    check_gains(in.save.has_value(), before);
  }

  void check_gains(bool store_answered, const ActiveGainsRecord& before) {
    const ActiveGainsRecord now = sup_.active_gains();
    if (same_gains(now.gains, before.gains) &&
        now.source_proposal_id == before.source_proposal_id) {
      return;
    }
    if (!store_answered)
      fail("gains changed without the store's answer", std::to_string(now.source_proposal_id));
    bool allowed = false;
    if (auto it = approved_.find(now.source_proposal_id);
        it != approved_.end() && same_gains(it->second, now.gains)) {
      allowed = true;  // an approval of a pending proposal, now on disk
    }
    if (!allowed && revert_sent_) {
      for (const HeadingGains& g : in_force_) allowed = allowed || same_gains(g, now.gains);
    }
    if (!allowed) {
      fail("gains changed without an approval of a pending proposal",
           "proposal " + std::to_string(now.source_proposal_id));
    }
    in_force_.push_back(now.gains);
  }

  AgentConfig config_;
  Supervisor sup_;
  SimulatedVessel vessel_;
  HeadingGains configured_;
  double t_ = 0.0;
  double link_lag_s_ = 0.0;
  std::optional<StoredGains> pending_store_;
  bool pending_revert_ = false;
  std::optional<SaveOutcome> save_ready_;
  std::vector<StoredGains> disk_;
  std::optional<TuningJob> job_;
  std::optional<ExperimentTuning> tuning_ready_;
  bool tuning_interim_ = false;
  std::set<std::tuple<std::string, std::uint64_t, std::uint64_t>> sent_;
  std::set<std::uint32_t> approvals_sent_;
  bool revert_sent_ = false;
  std::map<std::uint32_t, HeadingGains> approved_;
  std::vector<HeadingGains> in_force_;
};

// What the setup sends, as the ground station would.
class SetupSender {
 public:
  CommandRequest make(CommandKind kind, const Boat& boat) {
    CommandRequest c;
    c.sender = "setup";
    c.session = 1;
    c.command_id = ++id_;
    c.stamp_ns = static_cast<std::int64_t>(boat.link_s() * 1e9);
    c.kind = kind;
    return c;
  }

 private:
  std::uint64_t id_ = 0;
};

void run(Boat& boat, int steps, bool heartbeats) {
  for (int i = 0; i < steps; ++i) {
    std::vector<Heartbeat> hb;
    if (heartbeats && i % 8 == 0) hb.push_back(boat.heartbeat());
    boat.step({}, std::move(hb));
  }
}

// Brings the boat to the state byte 0 asks for.
void set_up(Boat& boat, std::uint8_t state) {
  SetupSender s;
  switch (state % 5) {
    case 0:  // idle
      return;
    case 1: {  // heading hold
      CommandRequest c = s.make(CommandKind::kSetHeading, boat);
      c.heading_rad = deg_to_rad(90.0);
      boat.step({c});
      run(boat, 40, true);
      return;
    }
    case 2: {  // an experiment running
      boat.step({s.make(CommandKind::kStartExperiment, boat)});
      run(boat, 160, true);
      return;
    }
    default: {  // a proposal pending, or approved and settled
      boat.step({s.make(CommandKind::kStartExperiment, boat)});
      for (int i = 0; i < 300 * 8 && boat.sup().autopilot().mode() == Mode::kSelfOscillation; ++i) {
        run(boat, 1, i % 8 == 0);
        if (boat.job_pending()) boat.answer_job(false);
      }
      run(boat, 2, true);
      if (boat.job_pending()) boat.answer_job(false);
      run(boat, 2, true);
      const auto& p = boat.sup().proposal();
      if (state % 5 == 3 || !p || p->state != ProposalState::kPending) return;
      CommandRequest a = s.make(CommandKind::kApprove, boat);
      a.proposal_id = p->proposal_id;
      boat.step({a});
      boat.answer_store(true);
      run(boat, 2, true);
      CommandRequest h = s.make(CommandKind::kSetHeading, boat);
      h.heading_rad = boat.sup().autopilot().telemetry().heading_rad;
      boat.step({h});
      run(boat, 20 * 8, true);
      return;
    }
  }
}

// A command as it comes off the link, field by field from the bytes.
class CommandDecoder {
 public:
  msg::Command decode(ByteReader& r, const Boat& boat) {
    msg::Command m;
    m.vehicle_id(r.u8() < 0xf8 ? std::string(kVehicle) : r.str(16));
    const std::uint8_t who = r.u8();
    std::string sender = who < 0xf0 ? kSenders[who % 3] : r.str(80);
    const std::uint8_t sess = r.u8();
    const std::uint64_t session = sess < 0xf0 ? kSessions[sess % 3] : (sess < 0xf8 ? 0 : r.u64());
    m.sender(sender);
    m.session(session);
    std::uint64_t& last = last_id_[{sender, session}];
    const std::uint8_t idb = r.u8();
    std::uint64_t id;
    if (idb < 0xc0) {
      id = ++last;
    } else if (idb < 0xe0) {
      id = last;  // a resend, or a reuse with other content
    } else if (idb < 0xf0) {
      id = idb & 1 ? 0 : (last > 3 ? last - 3 : 1);
    } else {
      id = r.u64();
    }
    m.command_id(id);
    const std::uint8_t st = r.u8();
    const auto now_ns = static_cast<std::int64_t>(boat.link_s() * 1e9);
    if (st < 0xe0) {
      m.stamp_ns(now_ns - static_cast<std::int64_t>(st) * 50'000'000);  // up to 11 s late
    } else {
      m.stamp_ns(static_cast<std::int64_t>(r.u64()));
    }
    m.kind(static_cast<msg::CommandKind>(r.enum_value(11)));
    m.heading_rad(r.f64());
    m.rudder_rad(r.f64());
    const std::uint8_t pb = r.u8();
    const std::uint32_t current = boat.sup().proposal() ? boat.sup().proposal()->proposal_id : 0;
    // The current proposal, the next one, the one before, or any id.
    const std::uint32_t near_ids[] = {current, current + 1, current - 1};
    m.proposal_id(pb < 0xc0 ? near_ids[pb % 3] : r.u32());
    m.estimator(static_cast<msg::Estimator>(r.enum_value(2)));
    m.model_method(static_cast<msg::ModelMethod>(r.enum_value(3)));
    // The experiment's values are zero (configured) unless the bytes say otherwise.
    const std::uint8_t ex = r.u8();
    m.relay_rudder_rad(ex & 1 ? r.f64() : 0.0);
    m.hysteresis_rad(ex & 2 ? r.f64() : 0.0);
    m.half_periods_required(ex & 4 ? r.u8() : 0u);
    m.spread_threshold(ex & 8 ? r.f64() : 0.0);
    m.time_limit_s(ex & 16 ? r.f64() : 0.0);
    m.safety_band_rad(ex & 32 ? r.f64() : 0.0);
    return m;
  }

 private:
  std::map<std::pair<std::string, std::uint64_t>, std::uint64_t> last_id_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ByteReader r(data, size);
  static const AgentConfig config = fuzz_config();
  Boat boat(config);
  const std::uint8_t first = r.u8();
  set_up(boat, first & 0x7f);

  CommandDecoder decoder;
  std::vector<CommandRequest> queued;
  std::vector<Heartbeat> heartbeats;
  std::uint64_t malformed = 0;
  bool computed = false;  // one identification computed per input at most (it is slow)
  auto flush = [&](int steps, bool ground) {
    for (int i = 0; i < steps; ++i) {
      if (ground && i % 8 == 0) heartbeats.push_back(boat.heartbeat());
      boat.step(std::exchange(queued, {}), std::exchange(heartbeats, {}),
                std::exchange(malformed, 0));
    }
  };
  for (int op = 0; op < 64 && !r.empty(); ++op) {
    const std::uint8_t b = r.u8();
    switch (b & 7) {
      case 0:
      case 1:
      case 2:
      case 3: {
        const msg::Command m = decoder.decode(r, boat);
        if (m.vehicle_id() != kVehicle) break;  // for another boat: the agent ignores it
        CommandRequest c;
        std::string error;
        if (from_msg(m, c, error)) {
          queued.push_back(std::move(c));
        } else {
          if (error.empty()) fail("from_msg refused without a reason", m.sender());
          ++malformed;
          static_cast<void>(rejection_msg(m, error, 0));
        }
        if (b & 8) flush(1, true);
        break;
      }
      case 4:
        flush(1 + (b >> 4), (b & 8) != 0);
        if (boat.job_pending()) {
          const bool compute = !computed && (b & 8) != 0 && r.u8() >= 0xc0;
          computed = computed || compute;
          boat.answer_job(compute);
        }
        break;
      case 5: {
        Heartbeat h;
        const std::uint8_t who = r.u8();
        h.sender = who < 0xf0 ? kSenders[who % 3] : r.str(80);
        h.session = r.u8() < 0xf0 ? kSessions[r.u8() % 3] : r.u64();
        h.stamp_ns = r.u8() < 0xf0 ? static_cast<std::int64_t>(boat.link_s() * 1e9)
                                   : static_cast<std::int64_t>(r.u64());
        heartbeats.push_back(std::move(h));
        break;
      }
      case 6:
        boat.answer_store((b & 8) == 0);
        break;
      case 7:
        if (b & 8) boat.lag_link(r.u8() * 0.1);  // the link clock runs ahead: packets stall
        flush(r.u8(), false);
        break;
    }
  }
  flush(2, true);
  if (first & 0x80) boat.stop();
  return 0;
}
