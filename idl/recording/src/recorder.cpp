#include "helmtune/recording/recorder.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <system_error>
#include <tuple>
#include <utility>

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

std::string file_name(const std::string& vehicle, const std::string& role, std::uint64_t unix_ns,
                      unsigned count) {
  const auto seconds = static_cast<std::time_t>(unix_ns / 1'000'000'000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  return vehicle + "_" + role + "_" + stamp + (count > 1 ? "_" + std::to_string(count) : "") +
         ".mcap";
}

namespace {

// (stamp, count) of a name file_name gives for vehicle and role; nullopt for any other name.
std::optional<std::pair<std::string, unsigned long>> parse_name(const std::string& name,
                                                                const std::string& prefix) {
  constexpr std::size_t kStamp = 16;  // YYYYmmddTHHMMSSZ
  const std::string_view suffix = ".mcap";
  if (name.size() < prefix.size() + kStamp + suffix.size()) return std::nullopt;
  if (name.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return std::nullopt;
  const std::string stamp = name.substr(prefix.size(), kStamp);
  for (std::size_t i = 0; i < kStamp; ++i) {
    const char c = stamp[i];
    const bool ok = i == 8 ? c == 'T' : i == 15 ? c == 'Z' : (c >= '0' && c <= '9');
    if (!ok) return std::nullopt;
  }
  const std::string rest =
      name.substr(prefix.size() + kStamp, name.size() - prefix.size() - kStamp - suffix.size());
  if (rest.empty()) return std::make_pair(stamp, 1ul);
  if (rest.size() < 2 || rest.size() > 10 || rest[0] != '_') return std::nullopt;
  unsigned long count = 0;
  for (std::size_t i = 1; i < rest.size(); ++i) {
    if (rest[i] < '0' || rest[i] > '9') return std::nullopt;
    count = count * 10 + static_cast<unsigned long>(rest[i] - '0');
  }
  return std::make_pair(stamp, count);
}

std::string mib(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(bytes) / 1048576.0);
  return buf;
}

}  // namespace

std::vector<std::filesystem::path> recordings(const std::filesystem::path& directory,
                                              const std::string& vehicle, const std::string& role) {
  const std::string prefix = vehicle + "_" + role + "_";
  std::vector<std::tuple<std::string, unsigned long, std::filesystem::path>> found;
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator(directory, ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    if (auto key = parse_name(it->path().filename().string(), prefix)) {
      found.emplace_back(key->first, key->second, it->path());
    }
  }
  std::sort(found.begin(), found.end());
  std::vector<std::filesystem::path> out;
  for (auto& f : found) out.push_back(std::move(std::get<2>(f)));
  return out;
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
                       std::uint64_t time_ns, std::uint64_t publish_ns, std::string key) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!status_.recording || closing_) return;
    if (queue_.size() >= options_.queue_capacity) {
      ++status_.dropped;
      return;
    }
    queue_.push_back({type, std::move(cdr), time_ns, publish_ns, std::move(key)});
  }
  wake_.notify_one();
}

void Recorder::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    const auto ready = [this] { return closing_ || !queue_.empty(); };
    if (chunk_since_) {
      // A chunk waits: written once it is flush_interval old, messages or not.
      wake_.wait_until(lock, *chunk_since_ + options_.flush_interval, ready);
    } else {
      wake_.wait(lock, ready);
    }
    auto fail = [&](const std::exception& e) {
      status_.recording = false;
      status_.warning = std::string("recording stopped: ") + e.what();
      queue_.clear();
      chunk_since_.reset();
    };
    while (!queue_.empty()) {
      Item item = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      try {
        write(item);
      } catch (const std::exception& e) {
        lock.lock();
        fail(e);
        lock.unlock();
      }
      lock.lock();
    }
    if (closing_) break;
    if (chunk_since_ && Clock::now() >= *chunk_since_ + options_.flush_interval) {
      lock.unlock();
      try {
        flush_chunk();
      } catch (const std::exception& e) {
        lock.lock();
        fail(e);
        lock.unlock();
      }
      lock.lock();
    }
  }
  lock.unlock();
  try {
    if (writer_.is_open()) writer_.close();
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> guard(mutex_);
    status_.warning = std::string("recording: closing failed: ") + e.what();
  }
  std::lock_guard<std::mutex> guard(mutex_);
  status_.bytes = closed_bytes_ + writer_.bytes_written();
}

void Recorder::open_file(std::uint64_t time_ns) {
  // A file started within the same second as another is numbered, never overwritten.
  std::filesystem::path path;
  for (unsigned count = 1;; ++count) {
    path = options_.directory / file_name(options_.vehicle_id, options_.role, time_ns, count);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) break;
  }
  mcap::WriterOptions w;
  w.chunk_size = options_.chunk_bytes;
  w.flush_interval = options_.flush_interval;
  w.compression = options_.compression;
  w.background_fsync = true;  // a slow fsync does not hold back the next chunk
  writer_.open(path, w);      // throws naming the path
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
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.recording = true;
    status_.file = path;
    status_.files.push_back(path);
    status_.bytes = closed_bytes_ + writer_.bytes_written();
  }
  if (options_.max_total_bytes > 0) enforce_total_cap();
}

// The state in force, first in the new file: by the time it was recorded, log time the file's
// start, publish time its own; the metadata record names them.
void Recorder::restate(std::uint64_t time_ns) {
  std::vector<const Item*> items;
  for (const auto& [key, item] : state_) items.push_back(&item);
  std::stable_sort(items.begin(), items.end(),
                   [](const Item* a, const Item* b) { return a->time_ns < b->time_ns; });
  if (!items.empty()) {
    writer_.write_metadata(kRestatedMetadata, {{"messages", std::to_string(items.size())},
                                               {"log_time_ns", std::to_string(time_ns)}});
  }
  for (const Item* item : items) {
    writer_.write_message(channels_.at(item->type), sequence_[item->type]++,
                          std::max(time_ns, item->time_ns), item->publish_ns, item->cdr);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  status_.restated += items.size();
}

void Recorder::flush_chunk() {
  writer_.flush();
  chunk_since_.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  status_.bytes = closed_bytes_ + writer_.bytes_written();
}

// Oldest first, never the current file, until the recordings of this vehicle and role fit.
void Recorder::enforce_total_cap() {
  const std::vector<std::filesystem::path> files =
      recordings(options_.directory, options_.vehicle_id, options_.role);
  std::vector<std::uint64_t> sizes;
  std::uint64_t total = 0;
  for (const std::filesystem::path& f : files) {
    std::error_code ec;
    const std::uint64_t size = f == writer_.path()
                                   ? writer_.bytes_written() + writer_.buffered_bytes()
                                   : std::filesystem::file_size(f, ec);
    sizes.push_back(ec ? 0 : size);
    total += sizes.back();
  }
  for (std::size_t i = 0; i < files.size() && total > options_.max_total_bytes; ++i) {
    if (files[i] == writer_.path() || undeletable_.count(files[i]) != 0) continue;
    std::error_code ec;
    const bool removed = std::filesystem::remove(files[i], ec);
    std::string text;
    if (removed) {
      text = "recording: deleted " + files[i].filename().string() + " (" + mib(sizes[i]) +
             "): the recordings of " + options_.vehicle_id + "/" + options_.role + " were " +
             mib(total) + ", over the cap of " + mib(options_.max_total_bytes);
      total -= sizes[i];
    } else {
      text = "recording: cannot delete " + files[i].string() + ": " +
             (ec ? ec.message() : std::string("gone"));
      undeletable_.insert(files[i]);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (removed) status_.deleted.push_back(files[i]);
    if (notices_.size() < 256) notices_.push_back(std::move(text));
  }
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
  if (!writer_.is_open()) return;  // stopped below the floor; the queue is being emptied
  if (item.time_ns >= next_space_check_ns_) {
    next_space_check_ns_ = item.time_ns + kSpaceCheckEveryNs;
    if (!disk_has_room()) {
      writer_.close();
      chunk_since_.reset();
      std::lock_guard<std::mutex> lock(mutex_);
      status_.bytes = closed_bytes_ + writer_.bytes_written();
      status_.recording = false;
      status_.file.clear();
      queue_.clear();
      return;
    }
    if (options_.max_total_bytes > 0) enforce_total_cap();
  }
  if (file_start_ns_ == 0) file_start_ns_ = item.time_ns;
  const bool too_big = writer_.bytes_written() + writer_.buffered_bytes() >= options_.rotate_bytes;
  const bool too_old =
      item.time_ns > file_start_ns_ &&
      static_cast<double>(item.time_ns - file_start_ns_) * 1e-9 >= options_.rotate_seconds;
  if (too_big || too_old) {
    writer_.close();
    chunk_since_.reset();
    closed_bytes_ += writer_.bytes_written();
    open_file(item.time_ns);
    restate(item.time_ns);
  }
  writer_.write_message(channels_.at(item.type), sequence_[item.type]++, item.time_ns,
                        item.publish_ns, item.cdr);
  if (is_state(item.type)) state_[{item.type, item.key}] = item;
  if (writer_.buffered_bytes() == 0) {
    chunk_since_.reset();  // the writer wrote the chunk (full or spanning flush_interval)
  } else if (!chunk_since_) {
    chunk_since_ = Clock::now();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.messages;
  status_.bytes = closed_bytes_ + writer_.bytes_written();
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

std::vector<std::string> Recorder::take_notices() {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::exchange(notices_, {});
}

}  // namespace helmtune::recording
