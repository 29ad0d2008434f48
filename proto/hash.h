// Content hashes (SHA-256, OpenSSL) for records and jobs: the same content always gets the
// same id, so re-running a campaign never duplicates work.
#pragma once

#include <string>
#include <vector>

namespace vida::proto {

// Lower-case hex SHA-256 of the bytes.
std::string Sha256Hex(const void* data, size_t size);
inline std::string Sha256Hex(const std::string& s) { return Sha256Hex(s.data(), s.size()); }

// Hash of a record: its dt and samples as little-endian float64.
std::string RecordHash(double dt, const std::vector<double>& samples);

}  // namespace vida::proto
