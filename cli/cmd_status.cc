// vida status: a campaign database summarised, from the file or from its running scheduler.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "cli/campaign_run.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/connect.h"
#include "cli/status_server.h"
#include "engine/common/clock.h"
#include "proto/messages.h"
#include "proto/peer_text.h"
#include "scheduler/status_summary.h"
#include "store/store.h"
#include "store/variants.h"
#include "worker/worker.h"

namespace vida::cli {

namespace {

// A number as `vida status` has always printed it: as SQLite renders a REAL ("%!.15g": 15
// significant digits, and a ".0" where printf would show none).
std::string SqlReal(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.15g", v);
  std::string s = b;
  if (s.find_first_of(".en") == std::string::npos)
    s += ".0";
  else if (const size_t e = s.find('e'); e != std::string::npos && s.find('.') == std::string::npos)
    s.insert(e, ".0");
  return s;
}

// SQLite's round(v, 2): printf's rounding to two decimals, read back.
double Round2(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f", v);
  return std::strtod(b, nullptr);
}

// A string of the summary as it is printed: escaped, since it may be a peer's (a worker's name,
// host or error; with --connect, the whole summary comes from the scheduler).
std::string Text(const nlohmann::json& v) { return proto::Printable(v.get<std::string>()); }

// The impact demand as `vida status` prints it (docs/demands.md): the counts, the peaks, and a
// warning when the impact law added energy. `d`: the summary's "demands".
void PrintDemands(const nlohmann::json& d, const std::string& engine) {
  const long results = d["results"].get<long>(), measured = d["measured_results"].get<long>();
  if (results == 0) {
    std::printf("impacts: n/a — no results yet\n");
    return;
  }
  const std::string law = d["impact_law"].is_string() ? Text(d["impact_law"]) : "";
  const std::string old = "n/a — results of " + engine;
  const std::string all = d["n_imp_all"].is_number()
                              ? std::to_string(d["n_imp_all"].get<long>()) + " (every rebound)"
                              : old;
  // Results of vida-engine 0.1 only: its n_imp counted every rebound above v_min.
  std::printf("impacts over %ld result(s): n_imp %ld (%s), n_imp_all %s\n", results,
              d["n_imp"].get<long>(),
              measured ? "approach >= count_speed"
                       : ("counted by " + engine + ": every rebound above v_min").c_str(),
              all.c_str());
  const nlohmann::json &stress = d["max_bending_stress_pa"], &force = d["max_support_force_n"];
  if (measured == 0 || !stress.is_number() || !force.is_number()) {
    std::printf("largest bending stress and support force: %s\n", old.c_str());
  } else {
    std::printf("largest bending stress %.4g MPa, largest support force %.4g kN",
                stress.get<double>() / 1e6, force.get<double>() / 1e3);
    if (measured < results)
      std::printf(
          " (over %ld of %ld results; the other %ld: n/a — results of an older vida-engine)",
          measured, results, results - measured);
    std::printf("\n");
  }
  const long gains = d["n_energy_gain"].is_number() ? d["n_energy_gain"].get<long>() : 0;
  if (gains > 0)
    std::printf(
        "WARNING: the impact law %s added energy in %ld impact(s) (%.4g J in all); mass_impulse "
        "never does (docs/demands.md, section 5)\n",
        law.empty() ? "of this campaign" : law.c_str(), gains,
        d["e_gain_j"].is_number() ? d["e_gain_j"].get<double>() : 0.0);
}

// The runs of the database's config, oldest first (the summary's "config_history"): when, the
// config's hash, what changed.
void PrintHistory(const nlohmann::json& history) {
  if (history.empty()) {
    std::printf("config history: n/a (a database made before vida stored it)\n");
    return;
  }
  std::printf("config history (%zu run(s); the stages and the report use the latest):\n",
              history.size());
  for (size_t i = 0; i < history.size(); ++i) {
    const nlohmann::json& r = history[i];
    std::string what = "first run";
    if (r["changed"].is_array() && !r["changed"].empty()) {
      what = "changed:";
      for (const nlohmann::json& k : r["changed"])
        what += (what.back() == ':' ? " " : ",") + Text(k);
    } else if (r["changed"].is_array()) {
      // The same sections; a different hash is comments or layout.
      what = i > 0 && history[i - 1]["config_hash"] != r["config_hash"]
                 ? "same sections (comments or layout changed)"
                 : "same config";
    }
    std::printf("  %3ld  %s UTC  %s  %-24s %s\n", r["run"].get<long>(), Text(r["time"]).c_str(),
                Text(r["config_hash"]).substr(0, 12).c_str(), Text(r["config_path"]).c_str(),
                what.c_str());
  }
}

// The verifications and the quarantined workers of a status summary (absent from an older
// scheduler's).
void PrintTrust(const nlohmann::json& j) {
  if (j.contains("verification")) {
    const nlohmann::json& v = j["verification"];
    const long checked = v["match"].get<long>() + v["mismatch"].get<long>();
    if (checked + v["withdrawn"].get<long>() > 0)
      std::printf(
          "verification: %ld result(s) run again on another worker, %ld the same bits, %ld "
          "different%s\n",
          checked, v["match"].get<long>(), v["mismatch"].get<long>(),
          v["withdrawn"].get<long>() ? " (and checks of withdrawn results)" : "");
  }
  if (!j.contains("quarantined")) return;
  for (const nlohmann::json& q : j["quarantined"])
    std::printf("QUARANTINED worker %s since %s UTC: %s; %ld result(s) withdrawn and run again\n",
                Text(q["worker"]).c_str(), Text(q["at"]).c_str(), Text(q["reason"]).c_str(),
                q["withdrawn"].get<long>());
}

// A stage's name as the progress lines print it.
std::string StageLabel(const std::string& stage) {
  if (stage == "direct") return "simulated front";
  if (stage == "ida") return "IDA";
  return stage;
}

// `s` seconds as "3 min 20 s", "2 h 05 min" or "45 s".
std::string Duration(double s) {
  const long t = std::lround(s);
  char b[48];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ld h %02ld min", t / 3600, (t / 60) % 60);
  else if (t >= 60)
    std::snprintf(b, sizeof b, "%ld min %02ld s", t / 60, t % 60);
  else
    std::snprintf(b, sizeof b, "%ld s", t);
  return b;
}

// The stage running, each stage's jobs and the pipeline's ETA (the summary's "stages",
// "running" and "pipeline"; absent from an older scheduler's summary).
void PrintStages(const nlohmann::json& j) {
  if (!j.contains("stages")) return;
  std::string running;
  for (const nlohmann::json& r : j["running"])
    running += (running.empty() ? "" : ", ") + StageLabel(Text(r));
  std::printf("%s\n", running.empty() ? "stage running: none (no job pending or running)"
                                      : ("stage running: " + running).c_str());
  std::string line;
  for (const nlohmann::json& s : j["stages"]) {
    const long total = s["total"], finished = s["done"].get<long>() + s["failed"].get<long>(),
               more = s["to_plan"];
    std::string part = StageLabel(Text(s["stage"])) + " ";
    if (total > 0) {
      part += std::to_string(finished) + "/" + std::to_string(total) + " finished";
      if (s["failed"].get<long>() > 0)
        part += " (" + std::to_string(s["failed"].get<long>()) + " failed)";
      if (more > 0)
        part += std::string(", ") + (s["to_plan_bound"].get<bool>() ? "up to " : "") +
                std::to_string(more) + " more to plan";
    } else {
      part += std::string("not planned yet (") + (s["to_plan_bound"].get<bool>() ? "up to " : "") +
              std::to_string(more) + " jobs)";
    }
    line += (line.empty() ? "" : "; ") + part;
  }
  std::printf("stages: %s\n", line.c_str());
  const nlohmann::json& p = j["pipeline"];
  const long jobs = p["jobs"], finished = p["finished"];
  std::string eta = "ETA n/a (no rate yet)";
  if (finished == jobs)
    eta = "every job finished";
  else if (p["eta_s"].is_number())
    eta = "ETA " + Duration(p["eta_s"].get<double>()) + " at " +
          SqlReal(Round2(p["rate_jobs_per_s"].get<double>())) + " jobs/s (the rate so far)";
  std::printf("pipeline: %ld of %s%ld jobs finished (%.1f %%), %s\n", finished,
              p["bound"].get<bool>() ? "at most " : "", jobs,
              jobs ? 100.0 * finished / jobs : 100.0, eta.c_str());
}

// The summary (scheduler/status_summary.h) as `vida status` prints it; `where`: the database or
// the scheduler it came from.
void PrintStatus(const nlohmann::json& j, const std::string& where) {
  const nlohmann::json& c = j["jobs"];
  const long total = c["total"], done = c["done"], failed = c["failed"];
  const nlohmann::json& t = j["totals"];
  const long n = t["results"];
  const double cpu = t["cpu_s"];
  const double span =
      n ? t["last_received_s"].get<double>() - t["first_received_s"].get<double>() : 0.0;
  std::printf("campaign %s (%s), T1 = %.4f s\n", Text(j["campaign"]).c_str(), where.c_str(),
              j["t1_s"].get<double>());
  std::printf(
      "jobs: %ld total, %ld done, %ld failed, %ld running, %ld pending (%.1f %% finished)\n", total,
      done, failed, c["leased"].get<long>(), c["pending"].get<long>(),
      total ? 100.0 * (done + failed) / total : 0.0);
  PrintStages(j);
  std::printf(
      "duplicate results ignored: %ld; CPU %.2f s in all, %.4f s per job; results over %.1f s\n",
      j["duplicates"].get<long>(), cpu, n ? cpu / n : 0.0, span);
  PrintDemands(j["demands"], Text(j["engine_version"]));
  PrintHistory(j["config_history"]);
  for (const nlohmann::json& w : j["warnings"])
    std::printf("WARNING (units): %s\n", Text(w).c_str());
  if (j.contains("sanity"))
    for (const nlohmann::json& w : j["sanity"])
      std::printf("WARNING (sanity): %s\n", Text(w).c_str());
  for (const nlohmann::json& v : j["validation"]) {
    // Where the surrogate is fitted, in words: the output as simulated, or its log1p / log.
    const std::string output = Text(v["output"]), transform = Text(v["transform"]);
    const std::string name = output == "o1" ? "O1" : output == "o2" ? "n_imp" : output;
    const std::string fitted =
        transform == "none" ? "the output as simulated" : transform + " of the output";
    std::printf(
        "surrogate validation of %s: out-of-sample Q² %s where it is fitted (%s), %s in the "
        "output's units; 95 %% intervals cover %.0f %% of %ld new points\n",
        name.c_str(), v["q2"].is_number() ? SqlReal(Round2(v["q2"].get<double>())).c_str() : "n/a",
        fitted.c_str(),
        v["q2_original"].is_number() ? SqlReal(Round2(v["q2_original"].get<double>())).c_str()
                                     : "n/a",
        100 * v["coverage"].get<double>(), v["points"].get<long>());
    if (v["warning"].is_string()) std::printf("WARNING: %s\n", Text(v["warning"]).c_str());
  }
  if (!j["workers"].empty()) {
    std::printf("\n%-28s %-16s %7s %-9s %9s %9s  %s\n", "worker", "host", "threads", "status",
                "done", "jobs/s", "last seen (UTC)");
    for (const nlohmann::json& w : j["workers"])
      std::printf("%-28s %-16s %7ld %-9s %9ld %9s  %s\n", Text(w["worker"]).c_str(),
                  Text(w["host"]).c_str(), w["threads"].get<long>(), Text(w["status"]).c_str(),
                  w["jobs_done"].get<long>(), SqlReal(w["jobs_per_s"].get<double>()).c_str(),
                  Text(w["last_seen"]).c_str());
  }
  PrintTrust(j);
  if (!j["failures"].empty()) {
    std::printf("\nfailed jobs (first 20):\n");
    for (const nlohmann::json& f : j["failures"])
      std::printf("  %s  %s gap %s cor %s sa %s, %ld attempt(s): %s\n",
                  Text(f["job"]).substr(0, 12).c_str(), Text(f["record"]).c_str(),
                  SqlReal(f["gap_m"].get<double>()).c_str(),
                  SqlReal(f["cor"].get<double>()).c_str(), SqlReal(f["sa_g"].get<double>()).c_str(),
                  f["attempts"].get<long>(), Text(f["error"]).c_str());
  }
}

// A variants campaign's database: each variant's state and decision, and the robust choice.
int VariantsStatus(const std::string& db, bool json) {
  auto vs = store::VariantsStore::Open(db, /*read_only=*/true);
  if (!vs) BadInput(vs.error());
  auto rows = (*vs)->Variants();
  if (!rows) RunFailed(rows.error());
  auto robustness = (*vs)->Robustness();
  if (!robustness) RunFailed(robustness.error());
  nlohmann::json out = {{"database", db}, {"variants", nlohmann::json::array()}};
  const auto opt = [](const auto& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  for (const store::VariantRow& r : *rows)
    out["variants"].push_back({{"name", r.name},
                               {"database", r.database},
                               {"overrides", r.overrides},
                               {"state", r.state},
                               {"jobs", opt(r.jobs)},
                               {"done", opt(r.done)},
                               {"failed", opt(r.failed)},
                               {"results_from", opt(r.results_from)},
                               {"decision", opt(r.decision)},
                               {"chosen_gap_m", opt(r.chosen_gap)},
                               {"chosen_cor", opt(r.chosen_cor)}});
  out["robust_choice"] = nullptr;
  std::set<std::string> comparing;
  for (const store::RobustnessRow& r : *robustness)
    if (r.compares) comparing.insert(r.variant);
  out["comparing"] = nlohmann::json(std::vector<std::string>(comparing.begin(), comparing.end()));
  for (const store::RobustnessRow& r : *robustness)
    if (r.robust)
      out["robust_choice"] = {
          {"gap_m", r.gap_m}, {"cor", r.cor}, {"worst_regret", opt(r.worst_regret)}};
  if (json) {
    std::cout << out.dump(2) << "\n";
    return kOk;
  }
  std::printf("%s: a variants campaign of %zu variants (docs/variants.md)\n", db.c_str(),
              rows->size());
  std::printf("  %-24s %-8s %-13s %s\n", "variant", "state", "jobs done", "decision");
  for (const store::VariantRow& r : *rows) {
    char jobs[40] = "-";
    if (r.jobs) std::snprintf(jobs, sizeof jobs, "%ld/%ld", r.done.value_or(0), *r.jobs);
    char decision[96] = "-";
    if (r.chosen_gap)
      std::snprintf(decision, sizeof decision, "gap %.4g m, COR %.4g", *r.chosen_gap,
                    *r.chosen_cor);
    else if (r.decision)
      std::snprintf(decision, sizeof decision, "%s", r.decision->c_str());
    std::printf("  %-24s %-8s %-13s %s\n", r.name.c_str(), r.state.c_str(), jobs, decision);
  }
  const nlohmann::json& robust = out["robust_choice"];
  if (!robust.is_null())
    std::printf(
        "robust choice: gap %.4g m, COR %.4g (worst-case regret +%.3g %% over the %zu variants "
        "that score every candidate)\n",
        robust["gap_m"].get<double>(), robust["cor"].get<double>(),
        100 * robust["worst_regret"].get<double>(), comparing.size());
  else if (!robustness->empty())
    std::printf("robust choice: none (no variant scores every candidate)\n");
  std::string left;
  for (const store::VariantRow& r : *rows)
    if (!robustness->empty() && !comparing.count(r.name))
      left += (left.empty() ? "" : ", ") + r.name;
  if (!left.empty())
    std::printf("not in the worst case (they score only some candidates): %s\n", left.c_str());
  std::printf("each variant's campaign: vida status --db %s/NAME.db\n",
              store::VariantsFolder(db).c_str());
  return kOk;
}

int Status(const std::string& db, bool json) {
  if (!std::filesystem::exists(db)) BadInput(db + ": no such file");
  if (store::IsVariantsDatabase(db)) return VariantsStatus(db, json);
  auto st = store::Store::OpenReadOnly(db);
  if (!st) BadInput(st.error());
  auto summary = scheduler::StatusSummary(**st);
  if (!summary) BadInput(summary.error());
  if (json) {
    std::cout << summary->dump(2) << "\n";
    return kOk;
  }
  PrintStatus(*summary, db);
  return kOk;
}

struct StatusCmd {
  std::string db, connect, keys, key_name = "worker";
  bool json = false;
  double timeout_s = 5;
};

// `vida status --connect`: the summary from the running scheduler (STATUS_REQUEST), not from the
// database file, so that a login node never reads a live SQLite database over NFS.
int StatusConnect(const StatusCmd& o) {
  if (auto e = worker::CheckEndpoint(o.connect); !e) BadInput("--connect: " + e.error());
  if (!(o.timeout_s > 0) || !std::isfinite(o.timeout_s)) BadInput("--timeout: must be above 0");
  zmq::context_t ctx(1);
  zmq::socket_t d(ctx, zmq::socket_type::dealer);
  d.set(zmq::sockopt::linger, 0);
  d.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
  if (!o.keys.empty()) {
    const ClientKeys k = LoadClientKeys(o.keys, o.key_name);
    d.set(zmq::sockopt::curve_serverkey, k.server);
    d.set(zmq::sockopt::curve_publickey, k.own.public_key);
    d.set(zmq::sockopt::curve_secretkey, k.own.secret_key);
  }
  d.connect(o.connect);
  const std::vector<std::string> req = proto::Encode(proto::StatusRequest{});
  d.send(zmq::buffer(req[0]), zmq::send_flags::sndmore);
  d.send(zmq::buffer(req[1]), zmq::send_flags::none);
  zmq::pollitem_t item = {d.handle(), 0, ZMQ_POLLIN, 0};
  const Clock& clock = SystemClock::Default();
  const double until = clock.Monotonic() + o.timeout_s;
  while (clock.Monotonic() < until) {
    zmq::poll(&item, 1, std::chrono::milliseconds(50));
    if (!(item.revents & ZMQ_POLLIN)) continue;
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(d, std::back_inserter(parts))) continue;
    std::vector<std::string> frames;
    for (auto& p : parts) frames.push_back(p.to_string());
    auto m = proto::Decode(frames);
    if (!m) RunFailed("status from " + o.connect + ": " + m.error());
    if (const auto* r = std::get_if<proto::Refuse>(&*m))
      RunFailed("the scheduler at " + o.connect + " refused: " + r->reason);
    const auto* s = std::get_if<proto::StatusReply>(&*m);
    if (!s) continue;  // a heartbeat or BYE meant for a worker session: not ours
    try {
      if (o.json)
        std::cout << s->status.dump(2) << "\n";
      else
        PrintStatus(s->status, o.connect);
    } catch (const nlohmann::json::exception& e) {
      RunFailed("status from " + o.connect + ": a summary this vida cannot read (" + e.what() +
                ")");
    }
    return kOk;
  }
  RunFailed("no status from " + o.connect + " within " + SqlReal(o.timeout_s) +
            " s: no scheduler listening there" +
            (o.keys.empty()
                 ? " (or it runs with --keys: give --keys DIR)"
                 : ", or it does not allow this key (vida keys allow on the scheduler)"));
  return kRunFailed;
}

}  // namespace

void AddStatusCommand(CLI::App& app, int& exit_code) {
  CLI::App* status = app.add_subcommand("status", "summarise a campaign database, live or not");
  auto st = std::make_shared<StatusCmd>();
  auto* db_opt =
      status->add_option("--db", st->db, "campaign database (not over NFS while it runs)");
  auto* connect_opt =
      status->add_option("--connect", st->connect,
                         "ask the running scheduler at ENDPOINT instead, e.g. tcp://host:5555");
  db_opt->excludes(connect_opt);
  status->add_option("--keys", st->keys,
                     "with --connect: CURVE keys folder (scheduler.pub, NAME.key)");
  status->add_option("--key-name", st->key_name,
                     "with --keys: this client's key pair (default worker)");
  status->add_option("--timeout", st->timeout_s,
                     "with --connect: seconds to wait for the answer (5)");
  status->add_flag("--json", st->json, "print JSON");
  auto sh = std::make_shared<std::pair<std::string, std::string>>();  // --http, --http-token
  status->add_option("--http", sh->first,
                     "with --db: serve the status page and JSON API on HOST:PORT until stopped "
                     "(loopback unless --http-token)");
  status->add_option("--http-token", sh->second, kHttpTokenHelp)->envname("VIDA_HTTP_TOKEN");
  status->callback([st, sh, &exit_code] {
    if (st->db.empty() == st->connect.empty())
      BadInput("status: give --db FILE or --connect ENDPOINT");
    if (!st->keys.empty() && st->connect.empty()) BadInput("status: --keys goes with --connect");
    if (!sh->second.empty() && sh->first.empty()) BadInput("--http-token: needs --http HOST:PORT");
    if (!sh->first.empty() && st->db.empty()) BadInput("--http: needs --db FILE");
    if (!sh->first.empty()) {
      exit_code = ServeStatus(sh->first, st->db, sh->second);
      return;
    }
    exit_code = st->connect.empty() ? Status(st->db, st->json) : StatusConnect(*st);
  });
}

}  // namespace vida::cli
