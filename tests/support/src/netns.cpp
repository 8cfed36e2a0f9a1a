#include "helmtune/test_support/netns.hpp"

#include <unistd.h>

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace helmtune::test_support {
namespace {

std::string joined(const std::vector<std::string>& argv) {
  std::string text;
  for (const std::string& a : argv) text += (text.empty() ? "" : " ") + a;
  return text;
}

std::string first_line(const std::string& text) {
  const std::string line = text.substr(0, text.find('\n'));
  return line.empty() ? std::string("no message") : line;
}

std::atomic<int> g_pairs{0};  // pairs made by this process, for unique names

constexpr const char* kLossTable = "helmtune_loss";

}  // namespace

std::string NetnsPair::unavailable_reason() {
  static std::once_flag once;
  static std::string reason;
  std::call_once(once, [] {
    if (::geteuid() != 0) {
      reason = "not root (euid " + std::to_string(::geteuid()) +
               "): network namespaces need CAP_NET_ADMIN; run the netns tests as root";
      return;
    }
    const std::string probe = "ht-probe-" + std::to_string(::getpid());
    const ProgramResult add = run_program({"ip", "netns", "add", probe});
    if (add.status != 0) {
      reason = "'ip netns add' failed (" + first_line(add.err + add.out) +
               "): this machine or container cannot make network namespaces";
      return;
    }
    run_program({"ip", "netns", "del", probe});
  });
  return reason;
}

NetnsPair::NetnsPair() {
  const int pid = static_cast<int>(::getpid());
  const int k = g_pairs.fetch_add(1);
  const std::string id = std::to_string(pid) + "-" + std::to_string(k);
  boat_ = "ht-boat-" + id;
  shore_ = "ht-shore-" + id;
  // Interface names hold 15 characters: "htb" + pid (up to 7 digits) + "x" + k.
  boat_if_ = "htb" + std::to_string(pid) + "x" + std::to_string(k);
  shore_if_ = "hts" + std::to_string(pid) + "x" + std::to_string(k);
  const int n = (pid + k) % 250 + 1;
  boat_address_ = "10.77." + std::to_string(n) + ".1";
  shore_address_ = "10.77." + std::to_string(n) + ".2";
  try {
    must({"ip", "netns", "add", boat_});
    must({"ip", "netns", "add", shore_});
    must({"ip", "link", "add", boat_if_, "netns", boat_, "type", "veth", "peer", "name", shore_if_,
          "netns", shore_});
    must({"ip", "-n", boat_, "addr", "add", boat_address_ + "/24", "dev", boat_if_});
    must({"ip", "-n", shore_, "addr", "add", shore_address_ + "/24", "dev", shore_if_});
    for (const std::string* ns : {&boat_, &shore_})
      must({"ip", "-n", *ns, "link", "set", "lo", "up"});
    set_link_up(true);
  } catch (...) {
    remove();
    throw;
  }
}

NetnsPair::~NetnsPair() { remove(); }

void NetnsPair::remove() noexcept {
  // Deleting a namespace deletes its end of the veth pair, which deletes the other end.
  for (const std::string* ns : {&boat_, &shore_}) {
    if (!ns->empty()) run_program({"ip", "netns", "del", *ns});
  }
}

void NetnsPair::must(const std::vector<std::string>& argv) const {
  const ProgramResult r = run_program(argv);
  if (r.status != 0) {
    throw std::runtime_error("'" + joined(argv) + "' failed with status " +
                             std::to_string(r.status) + ": " + first_line(r.err + r.out));
  }
}

std::vector<std::string> NetnsPair::in(const std::string& ns,
                                       const std::vector<std::string>& argv) {
  std::vector<std::string> out{"ip", "netns", "exec", ns};
  out.insert(out.end(), argv.begin(), argv.end());
  return out;
}

ProgramResult NetnsPair::run_in(const std::string& ns, const std::vector<std::string>& argv) const {
  return run_program(in(ns, argv));
}

ChildProcess NetnsPair::start_in(const std::string& ns, const std::vector<std::string>& argv,
                                 const std::filesystem::path& log) const {
  return ChildProcess(in(ns, argv), log);
}

void NetnsPair::set_loss(int percent) {
  if (percent < 0 || percent > 100) {
    throw std::invalid_argument("loss must be in [0, 100] %, got " + std::to_string(percent));
  }
  if (loss_percent_ > 0) {
    must(in(boat_, {"nft", "delete", "table", "inet", kLossTable}));
    loss_percent_ = 0;
  }
  if (percent == 0) return;
  must(in(boat_, {"nft", "add", "table", "inet", kLossTable}));
  loss_percent_ = percent;
  const std::string p = std::to_string(percent);
  must(in(boat_, {"nft", "add", "chain", "inet", kLossTable, "out",
                  "{ type filter hook output priority 0; }"}));
  must(in(boat_, {"nft", "add", "chain", "inet", kLossTable, "in",
                  "{ type filter hook input priority 0; }"}));
  must(in(boat_, {"nft", "add", "rule", "inet", kLossTable, "out", "oifname", boat_if_, "numgen",
                  "random", "mod", "100", "<", p, "drop"}));
  must(in(boat_, {"nft", "add", "rule", "inet", kLossTable, "in", "iifname", boat_if_, "numgen",
                  "random", "mod", "100", "<", p, "drop"}));
}

void NetnsPair::set_rate_limit(int kbit_s) {
  const std::pair<const std::string*, const std::string*> ends[] = {{&boat_, &boat_if_},
                                                                    {&shore_, &shore_if_}};
  if (rate_limited_) {
    for (const auto& [ns, dev] : ends) must({"tc", "-n", *ns, "qdisc", "del", "dev", *dev, "root"});
    rate_limited_ = false;
  }
  if (kbit_s <= 0) return;
  for (const auto& [ns, dev] : ends) {
    must({"tc", "-n", *ns, "qdisc", "add", "dev", *dev, "root", "tbf", "rate",
          std::to_string(kbit_s) + "kbit", "burst", "16kb", "latency", "400ms"});
  }
  rate_limited_ = true;
}

void NetnsPair::set_link_up(bool up) {
  const char* state = up ? "up" : "down";
  must({"ip", "-n", boat_, "link", "set", boat_if_, state});
  must({"ip", "-n", shore_, "link", "set", shore_if_, state});
}

NetnsPair::Bytes NetnsPair::boat_bytes() const {
  const std::vector<std::string> argv{"ip",   "-n",   boat_, "-s",    "-j",
                                      "link", "show", "dev", boat_if_};
  const ProgramResult r = run_program(argv);
  if (r.status != 0) {
    throw std::runtime_error("'" + joined(argv) + "' failed: " + first_line(r.err));
  }
  const nlohmann::json links = nlohmann::json::parse(r.out, nullptr, false);
  if (!links.is_array() || links.empty() || !links[0].contains("stats64")) {
    throw std::runtime_error("'" + joined(argv) + "' printed no stats64: " + first_line(r.out));
  }
  const nlohmann::json& stats = links[0]["stats64"];
  Bytes bytes;
  bytes.sent = stats["tx"]["bytes"].get<std::uint64_t>();
  bytes.received = stats["rx"]["bytes"].get<std::uint64_t>();
  return bytes;
}

}  // namespace helmtune::test_support
