// FlatBuffers <-> plain structs for the Envelope of proto/mvalign.fbs.
//
// decode() size-checks, checks the file identifier and runs the FlatBuffers verifier before any
// field is read, then checks what the verifier cannot (joint arrays of the canonical length,
// finite numbers where they matter). Every failure is a Status naming the field.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "core/messages.hpp"
#include "core/status.hpp"

namespace mvalign::wire {

inline constexpr std::size_t kMaxMessageBytes = 64u << 20;  // a raw 4K frame fits, with room
inline constexpr char kFileIdentifier[] = "MVA1";

std::string encode(const Message& message);
// A VideoFrame Envelope whose pixels are `pixels` (frame.data is not read): the capture's path,
// which copies the image once, into the buffer.
std::string encode_video(const EnvelopeHeader& header, const VideoFrame& frame, std::span<const std::uint8_t> pixels);
Result<Message> decode(std::span<const std::uint8_t> bytes);
inline Result<Message> decode(std::string_view bytes) {
  return decode(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
}

// Name of a payload alternative, as in the schema ("MocapFrame", ...).
const char* payload_name(const Payload& payload);

}  // namespace mvalign::wire

namespace mvalign::wire {

// One line that says what a message is: "seq 5 from pytest at 123 ns: ControlRequest recording_start '/tmp/rec.mcap'".
std::string describe(const Message& message);

}  // namespace mvalign::wire
