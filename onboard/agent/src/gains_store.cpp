#include "helmtune/agent/gains_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace helmtune::agent {
namespace {

using nlohmann::json;

constexpr const char* kFileName = "approved_gains.json";
constexpr const char* kTempSuffix = ".tmp";
constexpr int kFormatVersion = 2;  // 1: a single record at the top level, still read

std::string errno_text(int err) { return std::generic_category().message(err); }

[[noreturn]] void throw_errno(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(what + " " + path + ": " + errno_text(err));
}

// Writes all of `text` to `fd`, retrying short writes and EINTR. Returns 0 or an errno.
int write_all(int fd, const std::string& text) {
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

json to_json(const StoredGains& g) {
  return json{
      {"gains",
       {{"k_i_v_rad_per_rad_s", g.gains.k_i},
        {"k_p_v_rad_per_rad", g.gains.k_p},
        {"k_d_v_rad_s_per_rad", g.gains.k_d},
        {"drag_compensation_v_rad_s2", g.gains.drag_compensation},
        {"yaw_rate_limit_rad_s", g.gains.yaw_rate_limit_rps},
        {"bias_torque_v_rad", g.gains.bias_torque}}},
      {"model",
       {{"inertia_v_rad_s2", g.model.inertia},
        {"quadratic_drag_v_rad_s2", g.model.quadratic_drag},
        {"linear_drag_v_rad_s", g.model.linear_drag},
        {"bias_torque_v_rad", g.model.bias_torque}}},
      {"proposal_id", g.proposal_id},
      {"experiment_id", g.experiment_id},
      {"approved_by", g.approved_by},
      {"approved_unix_ms", g.approved_unix_ms},
  };
}

json to_json(const GainsHistory& h) {
  json history = json::array();
  for (const StoredGains& g : h.previous) history.push_back(to_json(g));
  return json{{"format_version", kFormatVersion},
              {"current", to_json(*h.current)},
              {"history", std::move(history)}};
}

// Reading a stored file: any problem is a std::runtime_error naming the key.
class Reader {
 public:
  Reader(const json& j, std::string path, std::set<std::string> keys)
      : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw std::runtime_error(name() + " is not an object");
    for (const auto& item : j_.items()) {
      if (keys.count(item.key()) == 0) {
        throw std::runtime_error("unexpected key " + name(item.key()));
      }
    }
  }
  const json& at(const std::string& key) const {
    if (!j_.contains(key)) throw std::runtime_error("missing key " + name(key));
    return j_.at(key);
  }
  Reader object(const std::string& key, std::set<std::string> keys) const {
    return Reader(at(key), name(key), std::move(keys));
  }
  double number(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_number()) throw std::runtime_error(name(key) + " is not a number: " + v.dump());
    return v.get<double>();
  }
  std::uint64_t unsigned_integer(const std::string& key, std::uint64_t max) const {
    const json& v = at(key);
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > max) {
      throw std::runtime_error(name(key) + " is not an integer in [0, " + std::to_string(max) +
                               "]: " + v.dump());
    }
    return v.get<std::uint64_t>();
  }
  std::string string(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_string()) throw std::runtime_error(name(key) + " is not a string: " + v.dump());
    return v.get<std::string>();
  }
  // The elements of an array of objects, each checked for `keys` and named key[i].
  std::vector<Reader> objects(const std::string& key, std::size_t max_size,
                              const std::set<std::string>& keys) const {
    const json& v = at(key);
    if (!v.is_array()) throw std::runtime_error(name(key) + " is not an array");
    if (v.size() > max_size) {
      throw std::runtime_error(name(key) + " has " + std::to_string(v.size()) +
                               " entries, at most " + std::to_string(max_size));
    }
    std::vector<Reader> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      out.emplace_back(v[i], name(key) + "[" + std::to_string(i) + "]", keys);
    }
    return out;
  }

 private:
  std::string name(const std::string& key = {}) const {
    if (key.empty()) return path_.empty() ? "the top level" : path_;
    return path_.empty() ? key : path_ + "." + key;
  }

  const json& j_;
  std::string path_;
};

const std::set<std::string> kRecordKeys = {"gains",         "model",       "proposal_id",
                                           "experiment_id", "approved_by", "approved_unix_ms"};

StoredGains record_from(const Reader& r) {
  StoredGains s;
  const Reader gains = r.object(
      "gains", {"k_i_v_rad_per_rad_s", "k_p_v_rad_per_rad", "k_d_v_rad_s_per_rad",
                "drag_compensation_v_rad_s2", "yaw_rate_limit_rad_s", "bias_torque_v_rad"});
  s.gains.k_i = gains.number("k_i_v_rad_per_rad_s");
  s.gains.k_p = gains.number("k_p_v_rad_per_rad");
  s.gains.k_d = gains.number("k_d_v_rad_s_per_rad");
  s.gains.drag_compensation = gains.number("drag_compensation_v_rad_s2");
  s.gains.yaw_rate_limit_rps = gains.number("yaw_rate_limit_rad_s");
  s.gains.bias_torque = gains.number("bias_torque_v_rad");
  const Reader model = r.object("model", {"inertia_v_rad_s2", "quadratic_drag_v_rad_s2",
                                          "linear_drag_v_rad_s", "bias_torque_v_rad"});
  s.model.inertia = model.number("inertia_v_rad_s2");
  s.model.quadratic_drag = model.number("quadratic_drag_v_rad_s2");
  s.model.linear_drag = model.number("linear_drag_v_rad_s");
  s.model.bias_torque = model.number("bias_torque_v_rad");
  constexpr auto kU32 = std::numeric_limits<std::uint32_t>::max();
  s.proposal_id = static_cast<std::uint32_t>(r.unsigned_integer("proposal_id", kU32));
  s.experiment_id = static_cast<std::uint32_t>(r.unsigned_integer("experiment_id", kU32));
  s.approved_by = r.string("approved_by");
  s.approved_unix_ms = static_cast<std::int64_t>(r.unsigned_integer(
      "approved_unix_ms", static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())));
  try {
    s.gains.validate();
    s.model.validate();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
  return s;
}

GainsHistory from_json(const json& j) {
  if (!j.is_object()) throw std::runtime_error("the top level is not an object");
  if (!j.contains("format_version")) throw std::runtime_error("missing key format_version");
  const json& version = j.at("format_version");
  if (!version.is_number_unsigned() ||
      (version.get<std::uint64_t>() != 1 && version.get<std::uint64_t>() != 2)) {
    throw std::runtime_error("format_version " + version.dump() +
                             " is not supported (expected 1 or 2)");
  }
  GainsHistory h;
  if (version.get<std::uint64_t>() == 1) {
    std::set<std::string> keys = kRecordKeys;
    keys.insert("format_version");
    h.current = record_from(Reader(j, "", keys));
    return h;
  }
  const Reader top(j, "", {"format_version", "current", "history"});
  h.current = record_from(top.object("current", kRecordKeys));
  for (const Reader& r : top.objects("history", GainsStore::kHistoryDepth, kRecordKeys)) {
    h.previous.push_back(record_from(r));
  }
  return h;
}

// What is on disk: nothing, a history, or a file that was rejected. `unreadable` tells a
// file that could not be read (replacing it could lose a good one) from one that was read
// and did not parse.
struct ReadOutcome {
  GainsHistory history;
  std::string error;
  bool unreadable = false;
};

ReadOutcome read_history(const std::string& file) {
  ReadOutcome out;
  auto reject = [&](const std::string& why, bool unreadable) {
    out.error = file + ": " + why;
    out.unreadable = unreadable;
    return out;
  };
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (status.type() == std::filesystem::file_type::not_found) return out;
  if (ec) return reject(ec.message(), true);
  if (status.type() != std::filesystem::file_type::regular) {
    return reject("not a regular file", true);
  }

  std::ifstream in(file, std::ios::binary);
  if (!in) return reject("cannot open: " + errno_text(errno), true);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return reject("cannot read", true);

  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::parse_error& e) {
    return reject("invalid JSON at byte " + std::to_string(e.byte) + ": " + e.what(), false);
  }
  try {
    out.history = from_json(j);
  } catch (const std::exception& e) {
    return reject(e.what(), false);
  }
  return out;
}

void validate_for_saving(const StoredGains& g, const std::string& path) {
  try {
    g.gains.validate();
    g.model.validate();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("refusing to save invalid gains to " + path + ": " + e.what());
  }
  if (g.approved_unix_ms < 0) {
    throw std::runtime_error("refusing to save gains with a negative approval time to " + path);
  }
}

}  // namespace

GainsStore::GainsStore(std::string directory) : dir_(std::move(directory)) {
  std::filesystem::create_directories(dir_);
}

std::string GainsStore::path() const { return (std::filesystem::path(dir_) / kFileName).string(); }

std::string GainsStore::temp_path() const { return path() + kTempSuffix; }

void GainsStore::save(const StoredGains& g) const {
  const std::string final_path = path();
  validate_for_saving(g, final_path);
  ReadOutcome old = read_history(final_path);
  if (old.unreadable) throw std::runtime_error("cannot save over " + old.error);
  GainsHistory next;
  next.current = g;
  if (old.history.current) {
    next.previous.reserve(kHistoryDepth);
    next.previous.push_back(std::move(*old.history.current));
    for (StoredGains& p : old.history.previous) {
      if (next.previous.size() == kHistoryDepth) break;
      next.previous.push_back(std::move(p));
    }
  }
  write(next);
}

StoredGains GainsStore::revert() const {
  ReadOutcome old = read_history(path());
  if (!old.error.empty()) throw std::runtime_error("cannot revert: " + old.error);
  if (!old.history.current) {
    throw std::runtime_error("nothing to revert to: no approved gains in " + path());
  }
  if (old.history.previous.empty()) {
    throw std::runtime_error("nothing to revert to: " + path() + " holds only proposal " +
                             std::to_string(old.history.current->proposal_id));
  }
  GainsHistory next;
  next.current = std::move(old.history.previous.front());
  next.previous.assign(std::make_move_iterator(old.history.previous.begin() + 1),
                       std::make_move_iterator(old.history.previous.end()));
  write(next);
  return *next.current;
}

StoredGains GainsStore::revert(const StoredGains& fallback) const {
  ReadOutcome old = read_history(path());
  if (!old.error.empty()) throw std::runtime_error("cannot revert: " + old.error);
  if (old.history.current && !old.history.previous.empty()) return revert();
  GainsHistory next;
  next.current = fallback;
  write(next);
  return fallback;
}

void GainsStore::write(const GainsHistory& h) const {
  const std::string final_path = path();
  const std::string tmp_path = temp_path();
  const std::string text = to_json(h).dump(2) + "\n";

  // O_NOFOLLOW: a symbolic link planted at the temporary name is refused, not written through.
  const int fd =
      ::open(tmp_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) throw_errno("cannot create", tmp_path, errno);
  int err = write_all(fd, text);
  const char* failed = "cannot write";
  if (err == 0 && ::fsync(fd) != 0) {
    err = errno;
    failed = "cannot fsync";
  }
  if (::close(fd) != 0 && err == 0) {
    err = errno;
    failed = "cannot close";
  }
  if (err != 0) {
    ::unlink(tmp_path.c_str());
    throw_errno(failed, tmp_path, err);
  }
  if (::rename(tmp_path.c_str(), final_path.c_str()) != 0) {
    err = errno;
    ::unlink(tmp_path.c_str());
    throw std::runtime_error("cannot rename " + tmp_path + " to " + final_path + ": " +
                             errno_text(err));
  }
  // The rename is durable only once the directory entry is on disk.
  const int dir_fd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) throw_errno("cannot open directory", dir_, errno);
  err = ::fsync(dir_fd) != 0 ? errno : 0;
  ::close(dir_fd);
  if (err != 0) throw_errno("cannot fsync directory", dir_, err);
}

std::optional<StoredGains> GainsStore::load(std::string* error) const {
  GainsHistory h = load_history(error);
  return std::move(h.current);
}

GainsHistory GainsStore::load_history(std::string* error) const {
  ReadOutcome r = read_history(path());
  if (error != nullptr) *error = r.error;
  return std::move(r.history);
}

std::vector<std::string> GainsStore::recover() const {
  std::vector<std::string> lines;
  const std::string tmp = temp_path();
  struct stat st {};
  if (::lstat(tmp.c_str(), &st) != 0) {
    if (errno != ENOENT) lines.push_back("cannot inspect " + tmp + ": " + errno_text(errno));
    return lines;
  }
  if (!S_ISREG(st.st_mode)) {
    lines.push_back(tmp + " is not a regular file; left in place (saves fail until it is gone)");
    return lines;
  }
  if (::unlink(tmp.c_str()) != 0) {
    lines.push_back("cannot remove " + tmp + " left by an interrupted save: " + errno_text(errno));
    return lines;
  }
  lines.push_back("removed " + tmp + " (" + std::to_string(st.st_size) +
                  " bytes) left by an interrupted save");
  return lines;
}

AsyncGainsSaver::AsyncGainsSaver(const GainsStore& store) : store_(store) {
  for (Slot& s : slots_) s.gains.approved_by.reserve(64);
  worker_ = std::thread([this] { run(); });
}

AsyncGainsSaver::~AsyncGainsSaver() {
  stopping_.store(true);
  wake_.fetch_add(1);
  wake_.notify_one();
  worker_.join();
}

std::uint64_t AsyncGainsSaver::submit(const StoredGains& g) { return enqueue(Job::kSave, &g); }

std::uint64_t AsyncGainsSaver::submit_revert() { return enqueue(Job::kRevert, nullptr); }

std::uint64_t AsyncGainsSaver::submit_revert(const StoredGains& fallback) {
  return enqueue(Job::kRevertOrFallback, &fallback);
}

std::uint64_t AsyncGainsSaver::enqueue(Job job, const StoredGains* g) {
  const std::lock_guard<std::mutex> lock(callers_);
  const std::uint64_t ticket = next_ticket_.load(std::memory_order_relaxed);
  if (stopping_.load() || ticket - next_poll_ >= kMaxPending) return 0;
  // Free: its previous ticket was polled, so the worker is done with it.
  Slot& s = slot(ticket);
  s.job = job;
  if (g != nullptr) s.gains = *g;  // copy-assigns into the reserved capacity
  next_ticket_.store(ticket + 1, std::memory_order_release);
  wake_.fetch_add(1, std::memory_order_release);
  wake_.notify_one();
  return ticket;
}

std::optional<AsyncGainsSaver::Result> AsyncGainsSaver::poll() {
  const std::lock_guard<std::mutex> lock(callers_);
  return take_next();
}

std::optional<AsyncGainsSaver::Result> AsyncGainsSaver::wait(std::chrono::milliseconds timeout) {
  std::uint64_t want = 0;
  {
    const std::lock_guard<std::mutex> lock(callers_);
    want = next_poll_;
  }
  {
    std::unique_lock<std::mutex> lock(done_mutex_);
    done_cv_.wait_for(lock, timeout, [&] { return done_upto_.load() > want; });
  }
  return poll();
}

bool AsyncGainsSaver::busy() const { return done_upto_.load() < next_ticket_.load(); }

std::optional<AsyncGainsSaver::Result> AsyncGainsSaver::take_next() {
  if (next_poll_ >= done_upto_.load(std::memory_order_acquire)) return std::nullopt;
  Result r = std::move(slot(next_poll_).result);
  ++next_poll_;
  return r;
}

void AsyncGainsSaver::run() {
  for (;;) {
    const std::uint32_t seen = wake_.load();
    const std::uint64_t ticket = done_upto_.load(std::memory_order_relaxed);
    if (ticket == next_ticket_.load(std::memory_order_acquire)) {
      if (stopping_.load()) return;  // and nothing left to write
      wake_.wait(seen);
      continue;
    }
    // The slot is this thread's until done_upto_ passes it.
    Slot& s = slot(ticket);
    Result r;
    r.ticket = ticket;
    try {
      if (s.job == Job::kSave) {
        store_.save(s.gains);
        r.current = s.gains;
      } else if (s.job == Job::kRevert) {
        r.current = store_.revert();
      } else {
        r.current = store_.revert(s.gains);
      }
      r.ok = true;
    } catch (const std::exception& e) {
      r.error = e.what();
    }
    s.result = std::move(r);
    done_upto_.store(ticket + 1, std::memory_order_release);
    // Taking the mutex orders this wake-up after wait()'s check of done_upto_.
    { const std::lock_guard<std::mutex> lock(done_mutex_); }
    done_cv_.notify_all();
  }
}

}  // namespace helmtune::agent
