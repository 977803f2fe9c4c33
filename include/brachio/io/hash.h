#pragma once
/// @file SHA-256 of bytes, as `sha256sum` prints it, for provenance: a config records the hash
/// of the problem file it was designed from, a run manifest the hash of the config file it ran.

#include <string>
#include <string_view>

namespace brachio::io {

/// The SHA-256 digest of `bytes` as 64 lowercase hexadecimal digits (FIPS 180-4; OpenSSL).
std::string Sha256Hex(std::string_view bytes);

}  // namespace brachio::io
