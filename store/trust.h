// What the scheduler records of the checks it makes of its workers (docs/reliability.md,
// "Results checked, not trusted"): the verification table (a finished job run again on another
// worker, and whether the two results are the same bits) and the quarantine table (a worker given
// no more jobs, and why). All writes go into the store's open transaction.
//
// Not thread-safe (one Store, one thread).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/dynamics/result_schema.h"
#include "store/store.h"

namespace vida::store {

// The stored outputs of job `seq` and the worker that produced them; none when the job has no
// stored result (withdrawn, or never stored).
struct StoredResult {
  dynamics::Outputs outputs;
  std::string worker;
};
Expected<std::optional<StoredResult>> StoredOutputs(Store& st, long seq);

// The first output whose bits differ between two results ("n_imp: 812 != 813"), or none when
// every output is the same bits.
std::optional<std::string> FirstDifference(const dynamics::Outputs& a, const dynamics::Outputs& b);

struct VerificationRow {
  long job_seq = 0;
  std::string job_id, first_worker, checking_worker;
  std::string outcome;                // match | mismatch | withdrawn
  std::optional<std::string> detail;  // the first difference of a mismatch
  // A mismatch's worker(s) found wrong by the referee ("a" or "a,b"); empty: nobody (both
  // agree with it, or it could not run the job).
  std::string wrong_worker;
};
Status RecordVerification(Store& st, const VerificationRow& v);

struct QuarantineRow {
  std::string worker, reason;
  long failures = 0, outcomes = 0;
  long withdrawn = 0;         // its results withdrawn and run again
  double quarantined_at = 0;  // s since the epoch
};
Status RecordQuarantine(Store& st, const QuarantineRow& q);
// The results of a quarantined worker withdrawn so far: added to its row.
Status AddWithdrawn(Store& st, const std::string& worker, long n);

// For vida status and the report: the workers quarantined, and the verifications by outcome.
struct TrustSummary {
  std::vector<QuarantineRow> quarantined;
  long matches = 0, mismatches = 0, withdrawn = 0;
};
// A database made before these tables has none of either.
Expected<TrustSummary> ReadTrust(Store& st);

}  // namespace vida::store
