// CURVE keys as text (Z85, 40 characters for 32 bytes) and key files. A key file holds a pair as
// two TOML lines, the format mvalignd --curve-keypair FILE and mvalign-client keygen write:
//   public-key = "Z85..."
//   secret-key = "Z85..."
// A file with a secret key that its group or others can read is refused: anyone who reads it can
// be the daemon (or the client) it belongs to.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "core/status.hpp"

namespace mvalign::transport {

struct CurveKeyPair {
  std::string public_z85, secret_z85;
};

// A 32-byte key as Z85 ("" when not 32 bytes); whether text is a Z85 key; Z85 back to 32 bytes.
std::string z85_of(std::string_view key32);
bool is_z85_key(std::string_view text);
std::string key_of_z85(std::string_view text);

std::optional<CurveKeyPair> new_key_pair();  // none: this libzmq has no CURVE
// Errors name the file: missing, unreadable, readable by others (with its mode), no secret key.
Result<CurveKeyPair> read_key_file(const std::string& path);
// Created with mode 0600; an existing file is not overwritten.
Status write_key_file(const std::string& path, const CurveKeyPair& keys);

}  // namespace mvalign::transport
