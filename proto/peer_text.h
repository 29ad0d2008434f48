// Strings a peer sends (worker and host names, job ids, error messages): how long they may be,
// and the one way any of them is printed (logs, `vida status`, the report).
//
// A name or an id longer than kMaxNameBytes is a protocol violation (Decode refuses the
// message); a free text (a FAILURE's message, a BYE's or a REFUSE's reason) longer than
// kMaxTextBytes is cut to it with a marker (Truncated). Printed, every peer string goes through
// Printable, so that no terminal control sequence a peer chose reaches a terminal or a log.
//
// Thread-safety: free functions, no shared state.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vida::proto {

// Worker and host names, job ids, record hashes (bytes). A host name is at most 255 bytes
// (RFC 1035), and so is a worker's default name, host:pid, in practice.
inline constexpr size_t kMaxNameBytes = 255;
// Free text: error messages and reasons (bytes).
inline constexpr size_t kMaxTextBytes = 1024;

// `s` when it has at most `max` bytes; otherwise its first bytes, cut at a character boundary,
// and " ... (N bytes cut)", in at most `max` bytes in all. REQUIRES: max >= 32.
std::string Truncated(std::string_view s, size_t max);

// `s` fit for a terminal or a log line: printable ASCII and valid UTF-8 kept, every other byte
// written \xNN — control characters (C0, DEL and the C1 range, whose CSI starts an escape
// sequence in some terminals), line and paragraph separators, bidirectional overrides and bytes
// that are not UTF-8. Idempotent: Printable(Printable(s)) == Printable(s) (a backslash is kept
// as it is, so an escape in the output is ambiguous only with a peer's own backslashes).
std::string Printable(std::string_view s);

}  // namespace vida::proto
