#include "merge.hpp"

#include <algorithm>
#include <exception>
#include <functional>
#include <string_view>

#include "helmtune/recording/recorder.hpp"
#include "log_core.hpp"

namespace helmtune::log {

std::vector<std::unique_ptr<Input>> open_inputs(const std::vector<std::filesystem::path>& paths) {
  std::vector<std::unique_ptr<Input>> inputs;
  std::vector<std::string> sources;
  for (const std::filesystem::path& path : paths) {
    auto in = std::make_unique<Input>();
    in->path = path;
    in->reader.open(path);
    in->source = source_label(path, in->reader.metadata());
    std::size_t s = 0;
    while (s < sources.size() && sources[s] != in->source) ++s;
    if (s == sources.size()) sources.push_back(in->source);
    in->source_index = s;
    const mcap::Statistics& st = in->reader.statistics();
    in->messages = st.message_count;
    in->first_ns = st.message_start_time;
    in->last_ns = st.message_end_time;
    inputs.push_back(std::move(in));
  }
  return inputs;
}

std::uint64_t first_log_time(const std::vector<std::unique_ptr<Input>>& inputs) {
  std::optional<std::uint64_t> first;
  for (const auto& in : inputs) {
    if (in->messages > 0 && (!first || in->first_ns < *first)) first = in->first_ns;
  }
  return first.value_or(0);
}

std::optional<Restated> restated_of(const std::vector<mcap::Metadata>& metadata) {
  for (const mcap::Metadata& m : metadata) {
    if (m.name != recording::kRestatedMetadata) continue;
    const auto count = m.metadata.find("messages");
    const auto time = m.metadata.find("log_time_ns");
    if (count == m.metadata.end() || time == m.metadata.end()) return std::nullopt;
    try {
      return Restated{std::stoull(count->second), std::stoull(time->second)};
    } catch (const std::exception&) {
      return std::nullopt;  // malformed: nothing counts as restated
    }
  }
  return std::nullopt;
}

MergedMessages::MergedMessages(const std::vector<std::unique_ptr<Input>>& inputs,
                               std::uint64_t start_ns, std::uint64_t end_ns,
                               std::optional<std::uint64_t> dedupe_window_ns)
    : inputs_(inputs), window_ns_(dedupe_window_ns) {
  for (const auto& in : inputs_) {
    cursors_.push_back(in->reader.messages(start_ns, end_ns));
    heads_.push_back(cursors_.back().next());
    const bool follows = std::any_of(inputs_.begin(), inputs_.end(), [&](const auto& other) {
      return other->source_index == in->source_index && other->first_ns < in->first_ns;
    });
    const std::optional<Restated> restated = restated_of(in->reader.metadata());
    restated_of_.push_back(follows && restated ? *restated : Restated{});
  }
}

std::optional<MergedMessages::Item> MergedMessages::next() {
  while (true) {
    std::optional<std::size_t> best;
    for (std::size_t i = 0; i < heads_.size(); ++i) {
      if (heads_[i] && (!best || heads_[i]->log_time < heads_[*best]->log_time)) best = i;
    }
    if (!best) return std::nullopt;
    Item item{*best, std::move(*heads_[*best])};
    heads_[*best] = cursors_[*best].next();
    Restated& restated = restated_of_[*best];
    if (restated.messages > 0 && item.message.log_time == restated.log_time_ns) {
      --restated.messages;  // the previous file has the original
      ++restated_;
      continue;
    }
    if (window_ns_ && duplicate(item)) {
      ++duplicates_;
      continue;
    }
    return item;
  }
}

bool MergedMessages::duplicate(const Item& item) {
  const std::uint64_t t = item.message.log_time;
  while (!seen_.empty() && seen_.front().log_time + *window_ns_ < t) seen_.pop_front();
  const auto& channels = inputs_[item.input]->reader.channels();
  const auto channel = channels.find(item.message.channel_id);
  const std::string topic = channel == channels.end() ? "" : channel->second.topic;
  const std::string_view bytes(reinterpret_cast<const char*>(item.message.data.data()),
                               item.message.data.size());
  const std::size_t hash = std::hash<std::string_view>{}(bytes) ^ std::hash<std::string>{}(topic);
  const std::size_t source = inputs_[item.input]->source_index;
  for (const Seen& s : seen_) {
    if (s.source != source && s.hash == hash && s.topic == topic && s.data == item.message.data) {
      return true;
    }
  }
  seen_.push_back(Seen{t, hash, source, topic, item.message.data});
  return false;
}

}  // namespace helmtune::log
