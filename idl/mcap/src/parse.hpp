// The content of Schema, Channel, Message and Metadata records (spec "Records"), shared by the
// reader and the salvage scan. Each throws ParseError on malformed content.
#pragma once

#include <string_view>

#include "helmtune/mcap/mcap.hpp"

namespace helmtune::mcap::detail {

Schema parse_schema(std::string_view content);
Channel parse_channel(std::string_view content);
Message parse_message(std::string_view content);
Metadata parse_metadata(std::string_view content);

}  // namespace helmtune::mcap::detail
