// Running totals of the results table, per (stage, worker), in the table result_totals: what
// `vida status` and the worker_throughput view report (counts, CPU, first and last result, the
// demand sums and peaks) without reading every result row, which at 10^7 results took a minute.
//
// Store::Complete adds each stored result to the pending sums of its transaction; they are
// written into result_totals in that same transaction, just before it commits (Store::Flush),
// so a result and its share of the totals are on disk together or not at all, whatever dies.
// A rolled-back transaction drops them with its results. A result updated or deleted by hand
// (SQL) sets meta.result_totals_stale through a trigger. A database made before the table
// existed, or flagged so, gets its totals summed anew from its results when a writer opens it;
// until then the reads (Store::ResultTotalsCurrent false) scan the results, as before.
//
// Not thread-safe (one Store, one thread).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>

#include "engine/common/expected.h"

namespace vida::store {

struct ResultRow;
class Store;

// The sums of one (stage, worker). Nullable sums (those of columns a version-1 database's rows
// lack, and the peaks of results that have none) are NULL while no result has a value.
struct ResultSums {
  long results = 0;
  double cpu_s = 0;
  std::optional<double> first_at, last_at;  // received_at, s since the epoch
  long n_imp = 0;
  std::optional<long> n_imp_all;
  long n_stress = 0;  // results with a bending stress
  std::optional<long> n_energy_gain;
  std::optional<double> e_gain_j, max_stress_pa, max_force_n;

  void Add(const ResultRow& r, double received_at);
};

class PendingTotals {
 public:
  void Add(const char* stage, const ResultRow& r, double received_at);
  bool empty() const { return sums_.empty(); }
  // Adds the pending sums to result_totals inside the store's open transaction; then none are
  // pending.
  Status WriteTo(Store& st);
  void Clear() {
    sums_.clear();
    last_ = nullptr;
  }

 private:
  using Key = std::pair<std::string, std::string>;  // stage, worker
  std::map<Key, ResultSums> sums_;
  std::pair<const Key, ResultSums>* last_ = nullptr;  // the entry of the last Add (a batch's)
};

// For Open(): the table (empty); the sums made anew from the results (a database made before
// the table existed, or one whose results were edited); the triggers that flag an edit.
const char* ResultTotalsCreateSql();
const char* ResultTotalsResumSql();
const char* ResultTotalsTriggersSql();

}  // namespace vida::store
