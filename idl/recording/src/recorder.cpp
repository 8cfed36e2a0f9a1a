#include "helmtune/recording/recorder.hpp"

#include <ctime>
#include <stdexcept>
#include <system_error>

namespace helmtune::recording {
namespace {

struct TypeInfo {
  transport::MessageType type;
  std::string_view topic;
  transport::Qos qos;
};

template <transport::Message T>
constexpr TypeInfo info() {
  return {transport::MessageTraits<T>::kType, transport::MessageTraits<T>::kTopic,
          transport::MessageTraits<T>::kQos};
}

constexpr TypeInfo kTypes[] = {
    info<msg::Telemetry>(),     info<msg::IdentificationStatus>(),
    info<msg::GainsProposal>(), info<msg::ActiveGains>(),
    info<msg::Command>(),       info<msg::CommandAck>(),
    info<msg::AgentStatus>(),   info<msg::Heartbeat>(),
    info<msg::AgentEvent>(),    info<msg::ExperimentData>(),
    info<msg::AgentLimits>(),
};

constexpr std::uint64_t kSpaceCheckEveryNs = 1'000'000'000;

}  // namespace

std::string file_name(const std::string& vehicle, const std::string& role, std::uint64_t unix_ns) {
  const auto seconds = static_cast<std::time_t>(unix_ns / 1'000'000'000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  return vehicle + "_" + role + "_" + stamp + ".mcap";
}

Recorder::Recorder(RecorderOptions options) : options_(std::move(options)) {
  std::error_code ec;
  std::filesystem::create_directories(options_.directory, ec);
  if (ec) {
    throw std::runtime_error("recording: cannot create " + options_.directory.string() + ": " +
                             ec.message());
  }
  const auto now =
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count());
  if (!disk_has_room()) {
    throw std::runtime_error("recording: " + status_.warning);
  }
  open_file(now);
  file_start_ns_ = 0;  // the duration counts from the first message's log time
  thread_ = std::thread([this] { run(); });
}

Recorder::~Recorder() { close(); }

void Recorder::enqueue(transport::MessageType type, std::vector<std::uint8_t> cdr,
                       std::uint64_t time_ns) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!status_.recording || closing_) return;
    if (queue_.size() >= options_.queue_capacity) {
      ++status_.dropped;
      return;
    }
    queue_.push_back({type, std::move(cdr), time_ns});
  }
  wake_.notify_one();
}

void Recorder::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return closing_ || !queue_.empty(); });
    while (!queue_.empty()) {
      Item item = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      try {
        write(item);
      } catch (const std::exception& e) {
        lock.lock();
        status_.recording = false;
        status_.warning = std::string("recording stopped: ") + e.what();
        queue_.clear();
        lock.unlock();
      }
      lock.lock();
    }
    if (closing_) break;
  }
  lock.unlock();
  try {
    if (writer_.is_open()) writer_.close();
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> guard(mutex_);
    status_.warning = std::string("recording: closing failed: ") + e.what();
  }
}

void Recorder::open_file(std::uint64_t time_ns) {
  const std::filesystem::path path =
      options_.directory / file_name(options_.vehicle_id, options_.role, time_ns);
  mcap::WriterOptions w;
  w.chunk_size = options_.chunk_bytes;
  w.flush_interval = options_.flush_interval;
  w.compression = options_.compression;
  writer_.open(path, w);  // throws naming the path
  channels_.clear();
  sequence_.clear();
  for (const TypeInfo& t : kTypes) {
    const std::uint16_t schema =
        writer_.add_schema(transport::type_name(t.type), "omgidl", idl_text());
    channels_[t.type] = writer_.add_channel(t.topic, "cdr", schema,
                                            {{"qos", std::string(transport::to_string(t.qos))}});
  }
  writer_.write_metadata("helmtune", options_.header);
  file_start_ns_ = time_ns;
  std::lock_guard<std::mutex> lock(mutex_);
  status_.recording = true;
  status_.file = path;
  status_.files.push_back(path);
}

bool Recorder::disk_has_room() {
  std::error_code ec;
  const std::filesystem::space_info space = std::filesystem::space(options_.directory, ec);
  if (ec) return true;  // unknown: keep recording, the writes will tell
  if (space.available >= options_.min_free_bytes) return true;
  std::lock_guard<std::mutex> lock(mutex_);
  status_.warning = "recording stopped: " + std::to_string(space.available >> 20) +
                    " MiB free on " + options_.directory.string() + ", below the floor of " +
                    std::to_string(options_.min_free_bytes >> 20) + " MiB";
  return false;
}

void Recorder::write(const Item& item) {
  if (item.time_ns >= next_space_check_ns_) {
    next_space_check_ns_ = item.time_ns + kSpaceCheckEveryNs;
    if (!disk_has_room()) {
      writer_.close();
      std::lock_guard<std::mutex> lock(mutex_);
      status_.recording = false;
      status_.file.clear();
      queue_.clear();
      return;
    }
  }
  if (file_start_ns_ == 0) file_start_ns_ = item.time_ns;
  const bool too_big = writer_.bytes_written() + writer_.buffered_bytes() >= options_.rotate_bytes;
  const bool too_old =
      item.time_ns > file_start_ns_ &&
      static_cast<double>(item.time_ns - file_start_ns_) * 1e-9 >= options_.rotate_seconds;
  if (too_big || too_old) {
    writer_.close();
    open_file(item.time_ns);
  }
  writer_.write_message(channels_.at(item.type), sequence_[item.type]++, item.time_ns, item.time_ns,
                        item.cdr);
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.messages;
}

void Recorder::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_) return;
    closing_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  status_.recording = false;
  status_.file.clear();
}

RecorderStatus Recorder::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

}  // namespace helmtune::recording
