// The results table of a campaign database, made from the engine's output table
// (engine/dynamics/result_schema.h): its CREATE TABLE text, the INSERT of Store::Complete and
// its section of docs/schema.md. Pure functions of constant tables; thread-safe.
#pragma once

#include <string>
#include <vector>

#include "engine/common/expected.h"

namespace vida::store {

// One column of the results table.
struct ResultColumn {
  std::string name;
  std::string sql;   // type and constraints
  std::string unit;  // as docs/schema.md shows it; "" for none
  std::string doc;   // markdown
  int since = 1;     // the schema version that added it; later ones are NULL in older rows
};

// Every column in table order: the job's (job_seq, job_id), one per engine output, then what
// the worker and the scheduler add (cpu_s, worker, received_at).
const std::vector<ResultColumn>& ResultColumns();

// "CREATE TABLE IF NOT EXISTS results (...);" with every column in table order.
std::string ResultsTableSql();

// The statements that bring the results table of a database at schema version `from` to the
// current one: one "ALTER TABLE results ADD COLUMN ..." per column added since, then the
// values older rows can be given exactly (n_imp_all: version 1 counted every rebound above
// v_min as n_imp). Empty when `from` is current. A column in `present` (the table's own, from
// PRAGMA table_info) is not added again.
std::vector<std::string> ResultsMigrationSql(int from,
                                             const std::vector<std::string>& present = {});

// The INSERT of one result row: every column, job_seq first, received_at last.
std::string ResultsInsertSql();

// The results table of docs/schema.md: its header and one row per column.
std::string ResultsTableMarkdown();

// `doc` (the text of docs/schema.md) with the table under its "### `results`" heading replaced
// by ResultsTableMarkdown(). Fails when the heading or its table is missing.
Expected<std::string> WithResultsTable(const std::string& doc);

}  // namespace vida::store
