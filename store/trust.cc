#include "store/trust.h"

#include <cstring>
#include <type_traits>

#include "store/statement.h"

namespace vida::store {

namespace {

// "SELECT <every output column> , worker FROM results WHERE job_seq = ?"
std::string StoredOutputsSql() {
  std::string sql = "SELECT ";
  dynamics::ForEachOutput([&](const auto& f) { sql += std::string(f.column) + ", "; });
  return sql + "worker FROM results WHERE job_seq = ?";
}

template <typename T>
std::string Shown(T v) {
  if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
  }
}

}  // namespace

Expected<std::optional<StoredResult>> StoredOutputs(Store& st, long seq) {
  static const std::string kSql = StoredOutputsSql();
  auto s = Statement::Read(st, kSql.c_str(), "reading a stored result to verify it");
  if (!s) return Error{s.error()};
  s->Bind(seq);
  auto row = s->Next();
  if (!row) return Error{row.error()};
  if (!*row) return std::optional<StoredResult>{};
  StoredResult r;
  int col = 0;
  // An output a version-1 row lacks (NULL) reads as 0 here: it then differs from a fresh run's
  // value and is reported as a mismatch of that column, never matched by accident.
  dynamics::ForEachOutput([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    if constexpr (std::is_integral_v<T>)
      r.outputs.*f.member = s->OptInt(col).value_or(0);
    else
      r.outputs.*f.member = s->OptReal(col).value_or(0.0);
    ++col;
  });
  r.worker = s->Text(col);
  VIDA_RETURN_IF_ERROR(s->Next());
  return std::optional<StoredResult>{std::move(r)};
}

std::optional<std::string> FirstDifference(const dynamics::Outputs& a, const dynamics::Outputs& b) {
  std::optional<std::string> diff;
  dynamics::ForEachOutput([&](const auto& f) {
    if (diff) return;
    const auto x = a.*f.member, y = b.*f.member;
    if (std::memcmp(&x, &y, sizeof x) != 0)
      diff = std::string(f.column) + ": " + Shown(x) + " != " + Shown(y);
  });
  return diff;
}

Status RecordVerification(Store& st, const VerificationRow& v) {
  auto s = Statement::Write(st,
                            "INSERT INTO verification (job_seq, job_id, first_worker,"
                            " checking_worker, outcome, detail, wrong_worker, checked_at) VALUES"
                            " (?, ?, ?, ?, ?, ?, ?, (julianday('now') - 2440587.5) * 86400.0)",
                            "recording a verification");
  if (!s) return Error{s.error()};
  const std::optional<std::string> wrong =
      v.wrong_worker.empty() ? std::nullopt : std::optional<std::string>(v.wrong_worker);
  s->Bind(v.job_seq, v.job_id, v.first_worker, v.checking_worker, v.outcome, v.detail, wrong);
  return s->Run();
}

Status RecordQuarantine(Store& st, const QuarantineRow& q) {
  auto s = Statement::Write(
      st,
      "INSERT INTO quarantine (worker, reason, failures, outcomes, withdrawn, quarantined_at)"
      " VALUES (?, ?, ?, ?, 0, (julianday('now') - 2440587.5) * 86400.0) ON CONFLICT(worker) DO"
      " UPDATE SET reason = excluded.reason, failures = excluded.failures,"
      " outcomes = excluded.outcomes, quarantined_at = excluded.quarantined_at",
      "recording a quarantined worker");
  if (!s) return Error{s.error()};
  s->Bind(q.worker, q.reason, q.failures, q.outcomes);
  VIDA_RETURN_IF_ERROR(s->Run());
  auto w = Statement::Write(st, "UPDATE workers SET status = 'quarantined' WHERE id = ?",
                            "recording a quarantined worker");
  if (!w) return Error{w.error()};
  w->Bind(q.worker);
  return w->Run();
}

Status AddWithdrawn(Store& st, const std::string& worker, long n) {
  auto s = Statement::Write(st, "UPDATE quarantine SET withdrawn = withdrawn + ? WHERE worker = ?",
                            "counting withdrawn results");
  if (!s) return Error{s.error()};
  s->Bind(n, worker);
  return s->Run();
}

Expected<TrustSummary> ReadTrust(Store& st) {
  TrustSummary t;
  for (const char* table : {"verification", "quarantine"}) {
    auto have = st.HasTable(table);
    if (!have) return Error{have.error()};
    if (!*have) return t;
  }
  {
    auto s = Statement::Read(st,
                             "SELECT worker, reason, failures, outcomes, withdrawn, quarantined_at"
                             " FROM quarantine ORDER BY quarantined_at, worker",
                             "reading the quarantined workers");
    if (!s) return Error{s.error()};
    while (true) {
      auto row = s->Next();
      if (!row) return Error{row.error()};
      if (!*row) break;
      t.quarantined.push_back(
          {s->Text(0), s->Text(1), s->Int(2), s->Int(3), s->Int(4), s->Real(5)});
    }
  }
  auto s = Statement::Read(st,
                           "SELECT coalesce(sum(outcome = 'match'), 0),"
                           " coalesce(sum(outcome = 'mismatch'), 0),"
                           " coalesce(sum(outcome = 'withdrawn'), 0) FROM verification",
                           "counting the verifications");
  if (!s) return Error{s.error()};
  auto row = s->Next();
  if (!row) return Error{row.error()};
  t.matches = s->Int(0);
  t.mismatches = s->Int(1);
  t.withdrawn = s->Int(2);
  VIDA_RETURN_IF_ERROR(s->Next());
  return t;
}

}  // namespace vida::store
