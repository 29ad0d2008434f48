#include "store/result_totals.h"

#include <algorithm>
#include <cmath>

#include "store/statement.h"
#include "store/store.h"

namespace vida::store {

namespace {

// a + b where either may be absent (NULL): absent only when both are.
template <typename T>
std::optional<T> Plus(const std::optional<T>& a, const std::optional<T>& b) {
  if (!a) return b;
  if (!b) return a;
  return *a + *b;
}

template <typename T, typename Pick>
std::optional<T> Either(const std::optional<T>& a, const std::optional<T>& b, Pick pick) {
  if (!a) return b;
  if (!b) return a;
  return pick(*a, *b);
}

// A value that SQLite stores as NULL (it binds NaN as NULL) is no value.
std::optional<double> Value(double v) {
  if (std::isnan(v)) return std::nullopt;
  return v;
}

}  // namespace

void ResultSums::Add(const ResultRow& r, double received_at) {
  const auto lesser = [](double a, double b) { return std::min(a, b); };
  const auto greater = [](double a, double b) { return std::max(a, b); };
  ++results;
  cpu_s += r.cpu_s;
  first_at = Either(first_at, std::optional<double>(received_at), lesser);
  last_at = Either(last_at, std::optional<double>(received_at), greater);
  n_imp += r.n_imp;
  n_imp_all = Plus(n_imp_all, std::optional<long>(r.n_imp_all));
  const std::optional<double> stress = Value(r.max_bending_stress);
  if (stress) ++n_stress;
  n_energy_gain = Plus(n_energy_gain, std::optional<long>(r.n_energy_gain));
  e_gain_j = Plus(e_gain_j, Value(r.e_gain));
  max_stress_pa = Either(max_stress_pa, stress, greater);
  max_force_n = Either(max_force_n, Value(r.max_support_force), greater);
}

void PendingTotals::Add(const char* stage, const ResultRow& r, double received_at) {
  // A batch's results come from one worker and mostly one stage: no key made for those.
  if (!last_ || last_->first.first != stage || last_->first.second != r.worker)
    last_ = &*sums_.try_emplace(Key{stage, r.worker}).first;
  last_->second.Add(r, received_at);
}

Status PendingTotals::WriteTo(Store& st) {
  // The SQL of Plus() and Either() above: coalesce(a + b, a, b) is NULL only when both are;
  // SQLite's two-argument min() and max() are NULL when either is.
  static constexpr const char* kAdd =
      "INSERT INTO result_totals (stage, worker, results, cpu_s, first_at, last_at, n_imp,"
      " n_imp_all, n_stress, n_energy_gain, e_gain_j, max_stress_pa, max_force_n)"
      " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (stage, worker) DO UPDATE SET"
      " results = results + excluded.results, cpu_s = cpu_s + excluded.cpu_s,"
      " first_at = coalesce(min(first_at, excluded.first_at), first_at, excluded.first_at),"
      " last_at = coalesce(max(last_at, excluded.last_at), last_at, excluded.last_at),"
      " n_imp = n_imp + excluded.n_imp,"
      " n_imp_all = coalesce(n_imp_all + excluded.n_imp_all, n_imp_all, excluded.n_imp_all),"
      " n_stress = n_stress + excluded.n_stress,"
      " n_energy_gain = coalesce(n_energy_gain + excluded.n_energy_gain, n_energy_gain,"
      " excluded.n_energy_gain),"
      " e_gain_j = coalesce(e_gain_j + excluded.e_gain_j, e_gain_j, excluded.e_gain_j),"
      " max_stress_pa = coalesce(max(max_stress_pa, excluded.max_stress_pa), max_stress_pa,"
      " excluded.max_stress_pa),"
      " max_force_n = coalesce(max(max_force_n, excluded.max_force_n), max_force_n,"
      " excluded.max_force_n)";
  // Each row leaves the pending sums once it is added: after a write that fails half-way only
  // the rest is pending, so no later write in the transaction adds a row twice (Flush then
  // rolls the transaction back: a write of it failed).
  last_ = nullptr;
  while (!sums_.empty()) {
    auto w = Statement::Write(st, kAdd, "adding to the result totals");
    if (!w) return Error{w.error()};
    // Write may have begun a new transaction, the old one lost with its sums (Store::Begin).
    if (sums_.empty()) break;
    const auto& [key, s] = *sums_.begin();
    w->Bind(key.first, key.second, s.results, s.cpu_s, s.first_at, s.last_at, s.n_imp, s.n_imp_all,
            s.n_stress, s.n_energy_gain, s.e_gain_j, s.max_stress_pa, s.max_force_n);
    VIDA_RETURN_IF_ERROR(w->Run());
    sums_.erase(sums_.begin());
  }
  return Status::Ok();
}

const char* ResultTotalsTriggersSql() {
  // Per row changed, one tiny write; vida itself never updates or deletes a result.
  return "CREATE TRIGGER IF NOT EXISTS results_deleted AFTER DELETE ON results BEGIN"
         " INSERT OR REPLACE INTO meta (key, value) VALUES ('result_totals_stale', '1'); END;"
         " CREATE TRIGGER IF NOT EXISTS results_updated AFTER UPDATE ON results BEGIN"
         " INSERT OR REPLACE INTO meta (key, value) VALUES ('result_totals_stale', '1'); END;";
}

const char* ResultTotalsResumSql() {
  return "DELETE FROM result_totals;"
         " INSERT INTO result_totals SELECT j.stage, r.worker, count(*), coalesce(sum(r.cpu_s), 0),"
         " min(r.received_at), max(r.received_at), coalesce(sum(r.n_imp), 0), sum(r.n_imp_all),"
         " count(r.max_bending_stress_pa), sum(r.n_energy_gain), sum(r.e_gain_j),"
         " max(r.max_bending_stress_pa), max(r.max_support_force_n)"
         " FROM results r JOIN jobs j ON j.seq = r.job_seq GROUP BY j.stage, r.worker;"
         " DELETE FROM meta WHERE key = 'result_totals_stale';";
}

const char* ResultTotalsCreateSql() {
  return "CREATE TABLE result_totals (stage TEXT NOT NULL, worker TEXT NOT NULL,"
         " results INTEGER NOT NULL, cpu_s REAL NOT NULL, first_at REAL, last_at REAL,"
         " n_imp INTEGER NOT NULL, n_imp_all INTEGER, n_stress INTEGER NOT NULL,"
         " n_energy_gain INTEGER, e_gain_j REAL, max_stress_pa REAL, max_force_n REAL,"
         " PRIMARY KEY (stage, worker)) WITHOUT ROWID;";
}

}  // namespace vida::store
