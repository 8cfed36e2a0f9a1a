// The CDR bytes of a message as Fast DDS writes them on the wire (encapsulation header
// included), for recording; and the message back from such bytes, for replay.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "helmtune/transport/topics.hpp"

namespace helmtune::transport {

// Throws std::runtime_error if the message cannot be serialized (e.g. a string too long).
template <Message T>
std::vector<std::uint8_t> to_cdr(const T& message);

// False (and `out` unspecified) when the bytes are not a valid encoding of T.
template <Message T>
bool from_cdr(const std::uint8_t* data, std::size_t size, T& out);

}  // namespace helmtune::transport
