#include "store/config_history.h"

#include "store/rows.h"
#include "store/statement.h"

namespace vida::store {

Status SeedConfigHistory(Store& st) {
  auto s =
      Statement::Write(st,
                       "INSERT INTO config_history (run_at, config_path, config_hash, config_text)"
                       " SELECT created_at, config_path, config_hash, config_text FROM campaign"
                       " WHERE NOT EXISTS (SELECT 1 FROM config_history)",
                       "seeding the config history");
  if (!s) return Error{s.error()};
  return s->Run();
}

Status AppendConfigRun(Store& st, const ConfigRun& r) {
  // The campaign first: without one there is nothing to append to, and nothing is written.
  auto u = Statement::Write(
      st, "UPDATE campaign SET config_path = ?, config_hash = ?, config_text = ? WHERE id = 1",
      "making the latest config the campaign's");
  if (!u) return Error{u.error()};
  u->Bind(r.config_path, r.config_hash, r.config_text);
  VIDA_RETURN_IF_ERROR(u->Run());
  if (u->changes() != 1) return Error{st.path() + ": holds no campaign to store a config for"};
  auto s = Statement::Write(st,
                            "INSERT INTO config_history (config_path, config_hash, config_text,"
                            " changed, warnings) VALUES (?, ?, ?, ?, ?)",
                            "storing the config history");
  if (!s) return Error{s.error()};
  s->Bind(r.config_path, r.config_hash, r.config_text, r.changed, r.warnings);
  return s->Run();
}

Expected<std::vector<ConfigRun>> ConfigHistory(Store& st) {
  auto has = st.HasTable("config_history");
  if (!has) return Error{has.error()};
  if (!*has) return std::vector<ConfigRun>{};
  auto s = Statement::Read(st,
                           "SELECT run, run_at, config_path, config_hash, config_text, changed,"
                           " warnings FROM config_history ORDER BY run",
                           "reading the config history");
  if (!s) return Error{s.error()};
  return AllRows(s.value(), [](Statement& r) {
    return ConfigRun{r.Int(0),  r.Real(1),    r.Text(2),   r.Text(3),
                     r.Text(4), r.OptText(5), r.OptText(6)};
  });
}

}  // namespace vida::store
