#include "report/time_history.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "engine/dynamics/simulation.h"
#include "engine/model/structure.h"
#include "proto/model_json.h"
#include "report/record_label.h"
#include "store/reads.h"

namespace vida::report {

namespace {

using nlohmann::json;

// The runs of one design chosen to be shown, and why.
struct Pick {
  const store::IdaPoint* run;
  std::string why;
};

// The picks of one design's runs (ida_curves order: record, then Sa).
std::vector<Pick> Choose(const std::vector<const store::IdaPoint*>& runs, const std::string& edp) {
  std::vector<Pick> out;
  std::vector<double> levels;
  for (const store::IdaPoint* r : runs) levels.push_back(r->sa_g);
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  if (levels.empty()) return out;
  const double mid = levels[(levels.size() - 1) / 2];
  std::vector<std::pair<double, const store::IdaPoint*>> at;
  for (const store::IdaPoint* r : runs)
    if (r->sa_g == mid)
      if (const auto v = store::EdpValue(*r, edp)) at.emplace_back(*v, r);
  if (!at.empty()) {
    std::vector<double> v;
    for (const auto& [x, r] : at) v.push_back(x);
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    const double median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    const auto nearest = std::min_element(at.begin(), at.end(), [&](const auto& a, const auto& b) {
      return std::abs(a.first - median) < std::abs(b.first - median);
    });
    out.push_back({nearest->second, "the record nearest the records' median " + edp +
                                        " at the middle level of the IDA's grid"});
  }
  const auto most = std::max_element(
      runs.begin(), runs.end(), [](const auto* a, const auto* b) { return a->n_imp < b->n_imp; });
  if ((*most)->n_imp > 0) {
    if (!out.empty() && out.front().run == *most)
      out.front().why += ", and the run with the most impacts";
    else
      out.push_back({*most, "the run with the most impacts"});
  }
  return out;
}

// About `max_points` of the `n` samples: per bin, the samples of its smallest and largest
// displacement, in time order (a peak that reaches the gap is never thinned away), and the last
// sample (the energies at the end of the run).
std::vector<size_t> Thinned(const std::vector<double>& disp, int max_points) {
  const size_t n = disp.size(), bins = std::max(1, max_points / 2 - 1);
  std::vector<size_t> keep;
  if (n <= static_cast<size_t>(max_points)) {
    for (size_t i = 0; i < n; ++i) keep.push_back(i);
    return keep;
  }
  const size_t width = (n + bins - 1) / bins;
  for (size_t a = 0; a < n; a += width) {
    const size_t b = std::min(n, a + width);
    const auto lo = std::min_element(disp.begin() + a, disp.begin() + b) - disp.begin();
    const auto hi = std::max_element(disp.begin() + a, disp.begin() + b) - disp.begin();
    keep.push_back(static_cast<size_t>(std::min(lo, hi)));
    if (lo != hi) keep.push_back(static_cast<size_t>(std::max(lo, hi)));
  }
  if (keep.back() != n - 1) keep.push_back(n - 1);
  return keep;
}

struct Engine {
  model::Structure structure;
  dynamics::SimulationOptions options;
};

}  // namespace

Expected<json> TimeHistories(store::Store& st, const store::CampaignRow& c, const std::string& edp,
                             const TimeHistoryOptions& o) {
  auto rows = store::IdaCurves(st);
  if (!rows) return Error{rows.error()};
  if (rows->empty()) return json{{"empty", "no IDA results: the ida stage has not run"}};
  // The engine of the campaign, as its workers ran it.
  const json model = json::parse(c.model_json, nullptr, false);
  const json integrator = json::parse(c.integrator_json, nullptr, false);
  auto spec = proto::ModelFromJson(model);
  if (!spec) return json{{"empty", "the campaign's model cannot be read: " + spec.error()}};
  auto options = proto::IntegratorFromJson(integrator);
  if (!options)
    return json{{"empty", "the campaign's integrator cannot be read: " + options.error()}};
  auto built = model::Structure::Build(*spec);
  if (!built) return json{{"empty", "the campaign's model cannot be built: " + built.error()}};
  // The integrator keeps a reference to the structure: both live on the heap, in this order.
  const auto engine = std::make_unique<Engine>(Engine{std::move(built).value(), *options});
  const auto run_with = dynamics::MakeIntegrator(engine->structure, engine->options.integrator);
  const model::BumperSpec& bumper = spec->bumpers.front();

  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  std::map<std::string, const store::RecordRow*> record;
  for (const store::RecordRow& r : *recs) record[r.hash] = &r;

  std::map<long, std::vector<const store::IdaPoint*>> designs;
  for (const store::IdaPoint& r : *rows) designs[r.design].push_back(&r);
  json out = {{"runs", json::array()}, {"notes", json::array()}};
  int shown = 0;
  for (const auto& [design, runs] : designs) {
    if (shown++ == o.max_designs) {
      out["notes"].push_back("only the first " + std::to_string(o.max_designs) + " of " +
                             std::to_string(designs.size()) + " IDA designs are shown");
      break;
    }
    for (const Pick& p : Choose(runs, edp)) {
      const store::IdaPoint& r = *p.run;
      const auto found = record.find(r.record_hash);
      auto scale = store::IdaScaleFactor(st, r.gap_m, r.cor, r.record_hash, r.sa_g);
      if (!scale) return Error{scale.error()};
      double dt = 0;
      std::vector<double> samples;
      std::string name;
      auto have = st.RecordSamples(r.record_hash, &dt, &samples, &name);
      if (!have) return Error{have.error()};
      if (!*have || !*scale || found == record.end()) {
        out["notes"].push_back("design " + std::to_string(design) + ": " + p.why +
                               " has no stored record or job to run again");
        continue;
      }
      motion::Record rec;
      rec.dt = dt;
      rec.accel = std::move(samples);
      dynamics::SimulationOptions so = engine->options;
      so.gap = r.gap_m;
      so.cor = r.cor;
      so.keep_events = true;
      std::vector<double> t, disp, e_in, e_dam, e_imp, e_mech;
      const dynamics::SimulationResult res =
          run_with->Run(motion::Scaled(rec, **scale), so, [&](const dynamics::HistorySample& h) {
            t.push_back(h.t);
            disp.push_back(h.disp);
            e_in.push_back(h.e_in);
            e_dam.push_back(h.e_dam);
            e_imp.push_back(h.e_imp);
            e_mech.push_back(h.e_kin + h.e_strain);
          });
      if (!res.ok) {
        out["notes"].push_back("design " + std::to_string(design) + ": " + p.why +
                               " did not run again: " + res.message);
        continue;
      }
      json thin = {{"t", json::array()},     {"disp", json::array()},  {"e_in", json::array()},
                   {"e_dam", json::array()}, {"e_imp", json::array()}, {"e_mech", json::array()}};
      for (size_t i : Thinned(disp, o.max_points)) {
        thin["t"].push_back(t[i]);
        thin["disp"].push_back(disp[i]);
        thin["e_in"].push_back(e_in[i]);
        thin["e_dam"].push_back(e_dam[i]);
        thin["e_imp"].push_back(e_imp[i]);
        thin["e_mech"].push_back(e_mech[i]);
      }
      // The counted impacts of the first bumper (the node the history follows), at its stop.
      const double gap = bumper.gap.value_or(r.gap_m);
      json it = json::array(), is = json::array();
      long counted = 0;
      for (const dynamics::ImpactEvent& ev : res.events) {
        if (ev.kind != dynamics::ImpactEvent::Kind::kImpact || ev.node != bumper.node ||
            std::abs(ev.v_before) < bumper.count_speed)
          continue;
        if (counted++ < o.max_impacts) {
          it.push_back(ev.t);
          is.push_back(ev.side);
        }
      }
      const store::RecordRow& rr = *found->second;
      out["runs"].push_back({{"design", design},
                             {"gap", r.gap_m},
                             {"cor", r.cor},
                             {"sa", r.sa_g},
                             {"scale_factor", **scale},
                             {"record", rr.name},
                             {"label", RecordLabel(rr)},
                             {"event", rr.event ? json(*rr.event) : json(nullptr)},
                             {"magnitude", rr.magnitude ? json(*rr.magnitude) : json(nullptr)},
                             {"why", p.why},
                             {"edp", edp},
                             {"edp_value", store::EdpValue(r, edp).value_or(NAN)},
                             {"bumper_node", bumper.node},
                             {"bumper_gap", gap},
                             {"count_speed", bumper.count_speed},
                             {"duration", res.duration},
                             {"decay_time", res.decay_time},
                             {"samples", t.size()},
                             {"n_imp_stored", r.n_imp},
                             {"n_imp", res.n_imp},
                             {"impacts_counted", counted},
                             {"impacts", {{"t", it}, {"side", is}}},
                             {"e_in_end", res.e_in},
                             {"e_dam_end", res.e_dam},
                             {"e_imp_end", res.e_imp},
                             {"e_mech_end", res.e_kin + res.e_strain},
                             {"history", thin}});
    }
  }
  if (out["runs"].empty())
    out["empty"] = out["notes"].empty() ? json("no IDA run to show") : out["notes"][0];
  return out;
}

}  // namespace vida::report
