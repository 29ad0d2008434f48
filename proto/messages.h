// The wire contract between scheduler and workers (DESIGN.md): multipart ZeroMQ messages.
//
//   frame 1  header  "vida/4 TYPE"        protocol name, version, message type
//   frame 2  body    JSON object          fields per type, below
//   frame 3  samples little-endian float64 (RECORD only)
//
//   HELLO          w->s {worker, host, pid, threads}
//   WELCOME        s->w {campaign, heartbeat_s, liveness, job_timeout_s, prefetch_per_thread,
//   model,
//                        integrator}  (job_timeout_s: optional, default 600)
//   REFUSE         s->w {reason}                      wrong version or not admitted
//   CREDIT         w->s {credit}                      more jobs the worker can take
//   JOB            s->w {jobs: [Job...]}
//   RECORD_REQUEST w->s {hash}
//   RECORD         s->w {hash, dt, name} + samples
//   RESULT         w->s {results: [Result...], credit, fields}  a Result is an object or (v3)
//                        a row of values in the order of "fields" (see ResultFields)
//   FAILURE        w->s {job, retryable, message, credit}
//   HEARTBEAT      both {held: [job ids], running: [job ids]} (worker) / {} (scheduler)
//   DRAIN          w->s {returned: [job ids]}         the worker is leaving after its jobs
//   BYE            both {reason}
//   STATUS_REQUEST c->s {}                              `vida status --connect` (no HELLO)
//   STATUS         s->c {status: object}               the summary `vida status --db` prints
//
// Version 3 batches: a worker holds a window of jobs the scheduler sizes to its threads and its
// measured rate (one JOB carries up to 256), and sends its results in batches (RESULT) within
// 20 ms; a peer of another version gets a REFUSE in its own version's header, naming both.
//
// Each type is a struct below (Hello ... Bye); Message is their variant. A message of another
// version, an unknown type, a body that is not a JSON object or lacks a field of its type is an
// error (Decode returns it, with its ErrorCode); nothing here throws.
//
// A body longer than its type needs is an error before it is parsed (HELLO, CREDIT,
// RECORD_REQUEST and STATUS_REQUEST: 4 KiB; FAILURE, BYE and REFUSE: 64 KiB). Peer strings are
// bounded (proto/peer_text.h): a HELLO's worker or host, a FAILURE's job, a
// RECORD_REQUEST's or RECORD's hash longer than kMaxNameBytes is an error; so is a result whose
// job id is (a bad result); longer ids in HEARTBEAT and DRAIN lists are skipped. A FAILURE's
// message and a BYE's or REFUSE's reason are cut to kMaxTextBytes with a marker, so that
// Decode(Encode(m)) gives m back only for texts within that bound.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "engine/common/expected.h"
#include "engine/dynamics/result_schema.h"

namespace vida::proto {

inline constexpr const char* kProtocol = "vida";
// 2: the demand outputs in RESULT (schema version 2); 3: batched leases and results, STATUS;
// 4: n_contact_steps in RESULT (schema version 5).
inline constexpr int kVersion = 4;

enum class Type {
  kHello,
  kWelcome,
  kRefuse,
  kCredit,
  kJob,
  kRecordRequest,
  kRecord,
  kResult,
  kFailure,
  kHeartbeat,
  kDrain,
  kBye,
  kStatusRequest,
  kStatus,
};
const char* Name(Type t);

// Largest message a peer accepts, in bytes (a 2^20-sample record is 8 MiB).
inline constexpr size_t kMaxMessageBytes = 64u << 20;

// The excitation of a harmonic job (bifurcation diagrams): a(t) = amplitude sin(2 pi f t).
struct HarmonicSpec {
  double amplitude = 0;  // m/s^2
  double frequency = 0;  // Hz
  int samples_per_period = 256;
  int transient_periods = 0, kept_periods = 0;
};

// One job as sent to a worker.
struct Job {
  std::string id;
  std::string kind = "simulation";  // simulation | harmonic | benchmark
  std::string record;               // record hash (simulation)
  double gap = 0, cor = 0, sa = 0, scale = 1;
  double work_s = 0;                     // benchmark: seconds to sleep
  std::optional<HarmonicSpec> harmonic;  // harmonic
};
nlohmann::json ToJson(const Job& j);
Expected<Job> JobFromJson(const nlohmann::json& j);

// One result as sent back: the engine's outputs (engine/dynamics/result_schema.h, one JSON key
// each, named as the member) and what only the worker knows.
struct Result : dynamics::Outputs {
  std::string job;
  double cpu_s = 0;  // s, wall time the worker spent on the job (the engine does not see it)
  // Harmonic jobs: the orbit's period (0: none found), impacts while sampled, and the
  // stroboscopic samples (disp_m, vel_ms) pairs.
  struct Harmonic {
    int orbit_period = 0;
    long n_imp_kept = 0;
    std::vector<double> poincare;
  };
  std::optional<Harmonic> harmonic;
};
nlohmann::json ToJson(const Result& r);
// Fails on missing fields, on numbers that are not finite and on values outside their physical
// range (dynamics::Range of each output, result_schema.h): negative counts, times or dissipated
// energies, o1 outside [0, 1], an energy beyond kMaxEnergyJ, an input energy below zero by more
// than round-off (kEnergyRoundOff of e_tot), a count beyond kMaxCount, a displacement beyond
// kMaxDispM, a residual beyond kMaxBalanceResidual, a decay beyond kMaxDurationS or a contact
// time beyond two of them (unless the job is harmonic), a speed, impulse, stress or force beyond
// kMaxSpeedMs, kMaxImpulseNs, kMaxStressPa or kMaxForceN, and n_imp above n_imp_all.
Expected<Result> ResultFromJson(const nlohmann::json& j);
// The same range checks on a result already in memory (a worker checks its own before sending).
Status CheckResult(const Result& r);
// The names of a version-3 result row, in order: job, cpu_s, then each output (RESULT's
// "fields"; a row's values follow them, and a decoder finds each value by its name).
nlohmann::json ResultFields();
// The bounds of the physical ranges, defined with the outputs.
using dynamics::kEnergyRoundOff;
using dynamics::kMaxBalanceResidual;
using dynamics::kMaxCount;
using dynamics::kMaxDispM;
using dynamics::kMaxDurationS;
using dynamics::kMaxEnergyJ;
using dynamics::kMaxForceN;
using dynamics::kMaxImpulseNs;
using dynamics::kMaxSpeedMs;
using dynamics::kMaxStressPa;

// ---- The messages, one struct each (the table at the top of this file). ----

struct Hello {  // w->s
  std::string worker, host;
  long pid = 0;
  long threads = 1;
};
struct Welcome {  // s->w
  std::string campaign;
  double heartbeat_s = 1.0;
  long liveness = 3;
  std::optional<double> job_timeout_s;  // absent from schedulers before job time limits
  long prefetch_per_thread = 2;
  nlohmann::json model = nlohmann::json::object(), integrator = nlohmann::json::object();
};
struct Refuse {  // s->w
  std::string reason;
};
struct Credit {  // w->s
  long credit = 0;
};
struct Jobs {  // s->w (JOB)
  std::vector<Job> jobs;
  // Jobs that JobFromJson refused: the worker says so (FAILURE) rather than dropping them.
  struct Bad {
    std::string id;  // empty when the job has no string id
    std::string error;
  };
  std::vector<Bad> bad;
};
// The body of a JOBS message: the bytes of BodyOf's JSON dump ({"jobs": [ToJson(job), ...]},
// keys sorted), made without a std::map per job (the scheduler sends one per leased job).
std::string JobsBody(const Jobs& m);

struct RecordRequest {  // w->s
  std::string hash;
};
struct Record {  // s->w
  std::string hash;
  double dt = 0;  // s
  std::string name;
  std::vector<double> samples;  // m/s^2, the third frame
};
struct Results {  // w->s (RESULT)
  std::vector<Result> results;
  // Results that ResultFromJson refused, with their place in the message's list (so that the
  // scheduler handles them in the order sent).
  struct Bad {
    size_t position = 0;
    std::string job;  // empty when the result has no string job id
    std::string error;
  };
  std::vector<Bad> bad;
  long credit = 0;
};
// Whether trying a failed job again makes sense (on the wire: "retryable").
enum class FailureKind { kRetryable, kPermanent };
struct Failure {  // w->s
  std::string job;
  FailureKind kind = FailureKind::kPermanent;
  std::string message;
  long credit = 0;
};
struct Heartbeat {  // both; the scheduler's carries neither list
  std::optional<std::vector<std::string>> held, running;
};
struct Drain {  // w->s
  std::vector<std::string> returned;
};
// Why a peer says BYE. The wire carries the text (ByeText); a text not listed is kOther.
enum class ByeReason {
  kCampaignComplete,  // "campaign complete": the worker exits
  kUnknownSession,    // "unknown session: say HELLO again": the worker reconnects
  kMalformed,         // "too many malformed messages": dropped by the scheduler
  kDrained,           // "drained": a worker leaving after its jobs
  kOther,             // any other text (Bye::text)
};
struct Bye {
  ByeReason reason = ByeReason::kOther;
  std::string text;  // kOther: the peer's text; otherwise ByeText(reason)
};
Bye MakeBye(ByeReason reason);
const char* ByeText(ByeReason reason);  // kOther: ""

struct StatusRequest {};  // c->s
struct StatusReply {      // s->c (STATUS)
  nlohmann::json status = nlohmann::json::object();
};

using Message = std::variant<Hello, Welcome, Refuse, Credit, Jobs, RecordRequest, Record, Results,
                             Failure, Heartbeat, Drain, Bye, StatusRequest, StatusReply>;
Type TypeOf(const Message& m);

// The frames of a message; Decode(Encode(m)) gives m back. `version`: the header's (a REFUSE to
// a peer of another version is written in its version, so that it can read why).
std::vector<std::string> Encode(const Message& m, int version = kVersion);
// The protocol version a message's header claims ("vida/N ..."), or nullopt.
std::optional<int> HeaderVersion(const std::vector<std::string>& frames);
// Fails with ErrorCode::kProtocolVersion for another protocol version, kMalformedMessage for
// anything else wrong (frames, header, body, a field missing or of the wrong type).
Expected<Message> Decode(const std::vector<std::string>& frames);

}  // namespace vida::proto
