#include "helmtune/agent/field_devices.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <variant>

#include "helmtune/angles.hpp"
#include "helmtune/field/nmea.hpp"
#include "helmtune/gpsd/gpsd_client.hpp"
#include "helmtune/io/maestro.hpp"
#include "helmtune/io/serial_port.hpp"
#include "helmtune/io/udp_receiver.hpp"

namespace helmtune::agent {
namespace {

constexpr int kReadTimeoutMs = 100;  // how often a reader looks at its stop flag
constexpr int kWriteTimeoutMs = 50;  // a Maestro command that cannot go out in this is lost
constexpr int kReplyTimeoutMs = 50;

std::string source_name(const HeadingSourceConfig& c) {
  switch (c.kind) {
    case HeadingSourceKind::kNmeaSerial:
      return "compass nmea_serial " + c.serial.device + " " + std::to_string(c.serial.baud);
    case HeadingSourceKind::kNmeaUdp:
      return "compass nmea_udp " + c.bind_address + ":" + std::to_string(c.udp_port) +
             (c.source_address.empty() ? "" : " from " + c.source_address);
    case HeadingSourceKind::kGpsd:
      return "compass gpsd " + c.gpsd_host + ":" + c.gpsd_port;
    case HeadingSourceKind::kSim:
      break;
  }
  return "compass sim";
}

field::ParseOptions parse_options(const HeadingSourceConfig& c) {
  field::ParseOptions o;
  o.require_checksum = c.require_checksum;
  if (c.declination_rad) o.declination_deg_east = rad_to_deg(*c.declination_rad);
  return o;
}

}  // namespace

// ---- NmeaStream ----------------------------------------------------------------------------

SensorStream::SensorStream(const HeadingSourceConfig& config, const VehicleClock& clock)
    : config_(config), clock_(clock) {
  status_.name = source_name(config_);
  status_.last_error = "not opened yet";
}

void SensorStream::start(std::function<void()> body) { thread_ = std::thread(std::move(body)); }

void SensorStream::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool SensorStream::wait_retry() {
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_for(lock, std::chrono::duration<double>(config_.retry_s), [this] { return stop_; });
  return !stop_;
}

bool SensorStream::stopping() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stop_;
}

CompassSample SensorStream::latest_heading() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return heading_;
}

std::optional<SpeedSample> SensorStream::latest_speed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return speed_;
}

std::optional<RpmSample> SensorStream::latest_rpm() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rpm_;
}

DeviceStatus SensorStream::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

NmeaStream::NmeaStream(const HeadingSourceConfig& config, const VehicleClock& clock)
    : SensorStream(config, clock) {
  start([this] { run(); });
}

void NmeaStream::run() {
  field::NmeaDecoder decoder(parse_options(config_));
  std::optional<io::SerialPort> port;
  std::optional<io::UdpReceiver> udp;
  bool ever_open = false;
  std::uint64_t magnetic_only = 0;  // headings refused as not true
  std::vector<char> buf(4096);
  auto set_error = [this](std::string e) {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.last_error = std::move(e);
    status_.connected = false;
  };
  while (!stopping()) {
    // Open (again) what is not open.
    if (!port && !udp) {
      try {
        if (config_.kind == HeadingSourceKind::kNmeaUdp) {
          io::UdpReceiverConfig u;
          u.bind_address = config_.bind_address;
          u.port = static_cast<std::uint16_t>(config_.udp_port);
          u.source_address = config_.source_address;
          udp.emplace(u);
        } else {
          port.emplace(config_.serial.device, config_.serial.baud);
        }
        std::lock_guard<std::mutex> lock(mutex_);
        status_.connected = true;
        if (ever_open) ++status_.reconnects;
        ever_open = true;
      } catch (const std::exception& e) {
        set_error(std::string("waiting for the device: ") + e.what());
        if (!wait_retry()) return;
        continue;
      }
    }
    std::string bytes;
    if (udp) {
      std::optional<io::Datagram> d = udp->receive(kReadTimeoutMs);
      if (!d) continue;
      bytes = std::move(d->payload);
      // A datagram is one or more whole sentences; the last may lack its line end.
      if (!bytes.empty() && bytes.back() != '\n' && bytes.back() != '\r') bytes += "\r\n";
    } else {
      const io::IoResult r = port->read_some(buf.data(), buf.size(), kReadTimeoutMs);
      if (r.status == io::IoStatus::kTimeout) continue;
      if (r.status != io::IoStatus::kOk) {
        set_error(config_.serial.device + ": " + io::to_string(r.status) +
                  (r.error.empty() ? "" : ": " + r.error) + "; reopening");
        port.reset();
        if (!wait_retry()) return;
        continue;
      }
      bytes.assign(buf.data(), r.bytes);
    }
    const double stamp = clock_.now_s();
    const std::vector<field::Sentence> sentences = decoder.feed(bytes);
    auto track = [&](const std::optional<double>& sog_mps, const std::optional<double>& cog_deg) {
      if (!sog_mps) return;
      speed_ =
          SpeedSample{{*sog_mps, cog_deg ? std::optional<double>(wrap_2pi(deg_to_rad(*cog_deg)))
                                         : std::nullopt},
                      stamp};
    };
    const field::NmeaCounters& k = decoder.counters();
    std::lock_guard<std::mutex> lock(mutex_);
    status_.connected = true;
    if (!k.last_error.empty())
      status_.last_error = k.last_error;
    else if (k.ok > 0)
      status_.last_error.clear();
    for (const field::Sentence& s : sentences) {
      if (const std::optional<field::HeadingFix> h = field::heading_of(s)) {
        // A magnetic heading with no declination to make it true is never taken as true.
        if (h->magnetic_only) {
          ++magnetic_only;
          status_.last_error = std::string(field::to_string(h->type)) +
                               " gives a magnetic heading and no variation: set "
                               "vehicle.heading.declination_deg";
          continue;
        }
        heading_.heading_rad = wrap_2pi(deg_to_rad(h->heading_deg_true));
        heading_.stamp_s = stamp;
        ++heading_.seq;
      } else if (const auto* rmc = std::get_if<field::RmcSentence>(&s)) {
        track(rmc->speed_over_ground_mps, rmc->course_over_ground_deg_true);
      } else if (const auto* vtg = std::get_if<field::VtgSentence>(&s)) {
        track(vtg->speed_over_ground_mps, vtg->course_over_ground_deg_true);
      } else if (const auto* rpm = std::get_if<field::RpmSentence>(&s)) {
        if (rpm->source == field::RpmSource::kShaft) rpm_ = RpmSample{rpm->rpm, stamp};
      }
    }
    status_.sentences_ok = k.ok - magnetic_only;
    status_.bad_checksum = k.bad_checksum + k.missing_checksum;
    status_.unparsable = k.unparsable + k.invalid + k.overlong + k.garbage + magnetic_only;
  }
}

// ---- GpsdStream ------------------------------------------------------------------------------

GpsdStream::GpsdStream(const HeadingSourceConfig& config, const VehicleClock& clock)
    : SensorStream(config, clock) {
  status_.last_error = "not connected yet";
  start([this] { run(); });
}

void GpsdStream::run() {
  gpsd::GpsdClientConfig gc;
  gc.host = config_.gpsd_host;
  gc.port = config_.gpsd_port;
  gpsd::GpsdClient client(gc);
  std::uint64_t heading_seq = 0, speed_seq = 0;
  while (!stopping()) {
    if (!client.connected()) {
      std::string error;
      if (!client.connect(&error)) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          status_.connected = false;
          status_.last_error = "waiting for gpsd: " + error;
        }
        if (!wait_retry()) return;
        continue;
      }
    }
    const gpsd::PollStatus p = client.poll(kReadTimeoutMs);
    std::lock_guard<std::mutex> lock(mutex_);
    const gpsd::GpsdCounters& k = client.counters();
    status_.connected = client.connected() && p != gpsd::PollStatus::kLost;
    status_.sentences_ok = k.reports;
    status_.unparsable = k.errors;
    status_.reconnects = k.reconnects;
    status_.last_error = client.last_error();
    if (p == gpsd::PollStatus::kLost) client.close();
    if (const auto& h = client.heading(); h && h->seq != heading_seq) {
      heading_seq = h->seq;
      heading_.heading_rad = wrap_2pi(deg_to_rad(h->heading_deg));
      heading_.stamp_s = clock_.from_monotonic_ns(h->stamp_ns);
      ++heading_.seq;
    }
    if (const auto& v = client.speed_over_ground(); v && v->seq != speed_seq) {
      speed_seq = v->seq;
      const auto& c = client.course_over_ground();
      speed_ = SpeedSample{
          {v->value, c ? std::optional<double>(wrap_2pi(deg_to_rad(c->value))) : std::nullopt},
          clock_.from_monotonic_ns(v->stamp_ns)};
    }
  }
}

// ---- MaestroRudder ---------------------------------------------------------------------------

double MaestroRudder::pulse_us(const MaestroConfig& c, double rudder_rad) {
  const double us = c.centre_us + c.sign * c.us_per_deg * rad_to_deg(rudder_rad);
  return std::clamp(us, c.min_us, c.max_us);
}

MaestroRudder::MaestroRudder(const MaestroConfig& config, double rudder_max_rad,
                             double rudder_rate_rps)
    : config_(config), rudder_max_rad_(rudder_max_rad) {
  // Maestro speed: 0.25 us per 10 ms. The configured servo rate as a pulse rate, rounded up:
  // the Maestro never slews slower than the servo the identification assumes (which would
  // add a lag it does not model), and asks at most one unit more of it.
  const double us_per_s = config_.us_per_deg * rad_to_deg(rudder_rate_rps);
  speed_units_ = std::clamp(static_cast<int>(std::ceil(us_per_s * 4.0 / 100.0 - 1e-9)), 1, 3000);
  status_.name =
      "rudder maestro " + config_.serial.device + " channel " + std::to_string(config_.channel);
  status_.last_error = "not connected yet";
  thread_ = std::thread([this] { run(); });
}

MaestroRudder::~MaestroRudder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_rad_ = 0.0;  // the last thing sent is the centre
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void MaestroRudder::command_rudder(double rudder_rad) {
  if (!std::isfinite(rudder_rad)) throw std::runtime_error("rudder command is not a number");
  std::lock_guard<std::mutex> lock(mutex_);
  if (!connected_) {
    throw std::runtime_error(status_.name + " is not connected: " + status_.last_error);
  }
  const double clamped = std::clamp(rudder_rad, -rudder_max_rad_, rudder_max_rad_);
  pending_rad_ = clamped;
  last_rad_ = clamped;
  wake_.notify_all();
}

double MaestroRudder::last_command_rad() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_rad_;
}

std::string MaestroRudder::fault() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return connected_ ? std::string() : status_.name + ": " + status_.last_error;
}

std::optional<double> MaestroRudder::measured_rad() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return measured_rad_;
}

DeviceStatus MaestroRudder::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  DeviceStatus s = status_;
  s.connected = connected_;
  return s;
}

// Writes the newest command; reads the feedback channel between commands (about 10 Hz); a
// failed write or read closes the port and it is opened again every second.
void MaestroRudder::run() {
  std::optional<io::SerialPort> port;
  bool ever_open = false;
  auto fail = [&](const std::string& what) {
    std::lock_guard<std::mutex> lock(mutex_);
    connected_ = false;
    status_.last_error = what;
    pending_rad_.reset();  // never queued across a disconnect
    measured_rad_.reset();
    port.reset();
  };
  while (true) {
    std::optional<double> target;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait_for(lock, std::chrono::milliseconds(port ? 100 : 1000),
                     [this] { return stop_ || pending_rad_.has_value(); });
      if (stop_ && !pending_rad_) return;
      target = std::exchange(pending_rad_, std::nullopt);
    }
    try {
      if (!port) {
        port.emplace(config_.serial.device, config_.serial.baud);
        io::MaestroClient client(*port);
        client.set_speed(config_.channel, speed_units_);
        client.set_target_us(config_.channel, pulse_us(config_, 0.0));
        client.get_errors(kReplyTimeoutMs);  // answers: it is a Maestro, and clears old errors
        std::lock_guard<std::mutex> lock(mutex_);
        connected_ = true;
        if (ever_open) ++status_.reconnects;
        ever_open = true;
        status_.last_error.clear();
        last_rad_ = 0.0;
      }
      io::MaestroClient client(*port);
      if (target) {
        client.set_target_us(config_.channel, pulse_us(config_, *target));
        std::lock_guard<std::mutex> lock(mutex_);
        ++status_.sentences_ok;
      }
      if (config_.feedback_channel >= 0) {
        // Input channels answer 0..1023 counts through Get Position (in quarter-us units the
        // client reads back as counts / 4).
        const double counts =
            4.0 * client.get_position_us(config_.feedback_channel, kReplyTimeoutMs);
        const double deg =
            (counts - config_.feedback_centre_counts) / config_.feedback_counts_per_deg;
        std::lock_guard<std::mutex> lock(mutex_);
        measured_rad_ = deg_to_rad(deg);
      }
    } catch (const std::exception& e) {
      fail(e.what());
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_ && !pending_rad_) return;
    }
  }
}

// ---- FieldVehicle ----------------------------------------------------------------------------

FieldVehicle::FieldVehicle(const AgentConfig& config) : config_(config) {
  if (config.vehicle.heading.kind == HeadingSourceKind::kGpsd) {
    stream_ = std::make_unique<GpsdStream>(config.vehicle.heading, clock_);
  } else {
    stream_ = std::make_unique<NmeaStream>(config.vehicle.heading, clock_);
  }
  rudder_ = std::make_unique<MaestroRudder>(config.vehicle.maestro, config.autopilot.rudder_max_rad,
                                            config.autopilot.rudder_rate_rps);
}

std::string FieldVehicle::describe() const {
  return stream_->status().name + ", " + rudder_->status().name;
}

std::vector<DeviceStatus> FieldVehicle::devices() const {
  return {stream_->status(), rudder_->status()};
}

std::optional<GroundTrack> FieldVehicle::ground_track(double max_age_s) const {
  const std::optional<SpeedSample> s = stream_->latest_speed();
  if (!s || clock_.now_s() - s->stamp_s > max_age_s) return std::nullopt;
  return s->track;
}

double FieldVehicle::propeller_n2() const {
  const PropellerSourceConfig& p = config_.vehicle.propeller;
  if (p.kind == PropellerSourceKind::kNmeaRpm) {
    const std::optional<RpmSample> r = stream_->latest_rpm();
    if (r && clock_.now_s() - r->stamp_s <= p.stale_s) return p.n2_per_rpm2 * r->rpm * r->rpm;
  }
  return config_.autopilot.propeller_n2;
}

}  // namespace helmtune::agent
