// SHA-256 (FIPS 180-4) of a byte string, as lowercase hex: fingerprints a protocol's source text in the plan
// and the run file. Pure function, any thread.
#pragma once

#include <string>
#include <string_view>

namespace pressrig::protocol {

std::string sha256_hex(std::string_view bytes);

}  // namespace pressrig::protocol
