#include "stages/stages.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <tuple>

#include "engine/analysis/fragility.h"
#include "engine/analysis/ida.h"
#include "engine/analysis/pareto.h"
#include "engine/common/format.h"
#include "scheduler/campaign.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::scheduler {

namespace {

std::vector<double> Std(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Vec FromStd(const std::vector<double>& v) {
  return Eigen::Map<const Vec>(v.data(), static_cast<Index>(v.size()));
}

Error NotRecorded(const std::string& edp) {
  return Error{"fragility.edp: " + edp +
               " is not recorded for some IDA runs (a database of vida-engine 0.1, before the "
               "demand measures): choose n_imp, max_abs_disp or o1, or re-run the campaign"};
}

}  // namespace

Expected<StagePoints> StagePointValues(store::Store& st, const std::string& stage) {
  auto rows = store::StageResults(st, stage);
  if (!rows) return Error{rows.error()};
  std::vector<Vec> xs;
  StagePoints c;
  std::optional<long> last;
  for (const store::PointResult& r : *rows) {
    if (last != r.design_point) {
      xs.push_back((Vec(3) << r.gap_m, r.cor, r.sa_g).finished());
      c.o1.emplace_back();
      c.o2.emplace_back();
      last = r.design_point;
    }
    c.o1.back().push_back(r.o1);
    c.o2.back().push_back(static_cast<double>(r.n_imp));
  }
  c.x.resize(static_cast<Index>(xs.size()), 3);
  for (size_t i = 0; i < xs.size(); ++i) c.x.row(static_cast<Index>(i)) = xs[i].transpose();
  return c;
}

namespace {

// One output's model for RunSurrogate: the mean of the transformed per-record values of each
// point, fitted by stochastic Kriging with their sampling variances (docs/surrogate.md), or by
// deterministic Kriging when `stochastic` is off or no point has two records. Appends each
// point's leave-one-out check to `loo`.
Expected<store::SurrogateModelRow> FitOutput(const std::string& name, const Mat& x,
                                             const std::vector<std::vector<double>>& per_point,
                                             const std::string& transform, bool stochastic,
                                             const surrogate::KrigingOptions& o,
                                             std::vector<store::ValidationPointRow>& loo) {
  const surrogate::Transform t = surrogate::TransformFromName(transform).value();
  auto v = surrogate::TransformedPointValues(per_point, t);
  if (!v) return Error{"surrogate (" + name + "): " + v.error()};
  const bool noisy = stochastic && v->noise.size() > 0;
  auto m = noisy ? surrogate::KrigingModel::Fit(x, v->mean, v->noise, o)
                 : surrogate::KrigingModel::Fit(x, v->mean, o);
  if (!m) return Error{"surrogate (" + name + "): " + m.error()};
  const surrogate::TransformedModel tm(*m, t);
  store::SurrogateModelRow row;
  row.output = name;
  row.trend = surrogate::Name(m->trend());
  row.kernel = surrogate::Name(m->kernel());
  row.theta = Std(m->theta());
  row.nugget = m->nugget();
  row.sigma2 = m->sigma2();
  row.beta = Std(m->beta());
  row.lower = Std(m->lower());
  row.upper = Std(m->upper());
  for (Index i = 0; i < x.rows(); ++i) row.inputs.push_back(Std(x.row(i).transpose()));
  row.outputs = Std(v->mean);
  row.neg_log_likelihood = m->neg_log_likelihood();
  row.loo_mse = m->loo_mse();
  row.q2 = m->q2();
  row.points = static_cast<long>(x.rows());
  row.transform = surrogate::Name(t);
  row.back_transform = "median";
  if (m->stochastic()) row.noise = Std(m->noise());
  row.q2_original = tm.q2_original();
  const std::vector<surrogate::TransformedModel::LooPoint> points = tm.LeaveOneOut();
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const auto r = static_cast<Index>(i);
    loo.push_back({name, x(r, 0), x(r, 1), x(r, 2), static_cast<long>(per_point[i].size()), p.value,
                   p.predicted, p.lower, p.upper});
  }
  return row;
}

}  // namespace

Expected<bool> RunSurrogate(store::Store& st, const config::StagesSpec& s) {
  auto c = StagePointValues(st, "campaign");
  if (!c) return Error{c.error()};
  if (c->x.rows() < 2) return Error{"surrogate: the campaign has no design-point means yet"};
  surrogate::KrigingOptions o;
  o.trend = surrogate::TrendFromName(s.trend).value();
  o.kernel = surrogate::KernelFromName(s.kernel).value();
  o.nugget = s.nugget;
  o.starts = s.starts;
  std::vector<store::SurrogateModelRow> models;
  std::vector<store::ValidationPointRow> loo;
  for (const auto& [name, values, transform] :
       {std::tuple{"o1", &c->o1, &s.o1_transform}, {"o2", &c->o2, &s.transform}}) {
    auto row = FitOutput(name, c->x, *values, *transform, s.stochastic, o, loo);
    if (!row) return Error{row.error()};
    models.push_back(std::move(row).value());
  }
  if (auto r = store::ReplaceSurrogateModels(st, models); !r) return r;
  if (auto r = store::ReplaceLooPoints(st, loo); !r) return r;
  return st.Flush();
}

Expected<surrogate::TransformedModel> LoadSurrogate(store::Store& st, const std::string& output) {
  auto row = store::SurrogateModel(st, output);
  if (!row) return Error{row.error()};
  if (!*row) return Error{"no surrogate model for " + output + ": run the surrogate stage first"};
  const store::SurrogateModelRow& r = **row;
  Mat x(static_cast<Index>(r.inputs.size()), 3);
  for (size_t i = 0; i < r.inputs.size(); ++i) {
    if (r.inputs[i].size() != 3)
      return Error{st.path() + ": surrogate_models: an input that is not (gap, COR, Sa)"};
    x.row(static_cast<Index>(i)) = FromStd(r.inputs[i]).transpose();
  }
  auto trend = surrogate::TrendFromName(r.trend);
  auto kernel = surrogate::KernelFromName(r.kernel);
  if (!trend || !kernel) return Error{"surrogate_models: unknown trend or kernel"};
  auto transform = surrogate::TransformFromName(r.transform);
  if (!transform) return Error{st.path() + ": surrogate_models.transform: " + transform.error()};
  if (r.back_transform != "median")
    return Error{st.path() + ": surrogate_models.back_transform: unknown '" + r.back_transform +
                 "' (median)"};
  auto m = r.noise ? surrogate::KrigingModel::WithHyperparameters(
                         x, FromStd(r.outputs), *trend, *kernel, FromStd(r.theta), r.nugget,
                         FromStd(r.lower), FromStd(r.upper), FromStd(*r.noise), r.sigma2)
                   : surrogate::KrigingModel::WithHyperparameters(
                         x, FromStd(r.outputs), *trend, *kernel, FromStd(r.theta), r.nugget,
                         FromStd(r.lower), FromStd(r.upper));
  if (!m) return Error{st.path() + ": surrogate_models (" + output + "): " + m.error()};
  return surrogate::TransformedModel(std::move(m).value(), *transform);
}

Expected<bool> RunPareto(store::Store& st, const config::StagesSpec& s) {
  auto m1 = LoadSurrogate(st, "o1");
  if (!m1) return Error{m1.error()};
  auto m2 = LoadSurrogate(st, "o2");
  if (!m2) return Error{m2.error()};
  const Vec lo = m1->lower(), hi = m1->upper();
  const int g = s.grid;
  auto at = [&](int k, int i) { return lo(k) + (hi(k) - lo(k)) * i / (g - 1); };
  std::vector<double> o1, o2;
  std::vector<Vec> pts;
  std::vector<store::ParetoGridRow> grid;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j)
      for (int k = 0; k < g; ++k) {
        const Vec p = (Vec(3) << at(0, i), at(1, j), at(2, k)).finished();
        const auto a = m1->Predict(p), b = m2->Predict(p);
        o1.push_back(a.mean);
        o2.push_back(b.mean);
        pts.push_back(p);
        grid.push_back({p(0), p(1), p(2), a.mean, b.mean, a.variance, b.variance});
      }
  std::vector<store::ParetoFrontRow> fronts;
  const auto front = analysis::ParetoFront(o1, o2);
  for (size_t r = 0; r < front.size(); ++r) {
    const Vec& p = pts[front[r]];
    fronts.push_back({store::FrontKind::kGlobal, std::nullopt, static_cast<long>(r), p(0), p(1),
                      p(2), o1[front[r]], o2[front[r]]});
  }
  std::vector<double> levels = s.sa_levels;
  if (levels.empty())
    for (int k = 0; k < 5; ++k) levels.push_back(lo(2) + (hi(2) - lo(2)) * k / 4.0);
  for (double sa : levels) {
    std::vector<double> a, b;
    std::vector<Vec> q;
    for (int i = 0; i < g; ++i)
      for (int j = 0; j < g; ++j) {
        const Vec p = (Vec(3) << at(0, i), at(1, j), sa).finished();
        a.push_back(m1->Predict(p).mean);
        b.push_back(m2->Predict(p).mean);
        q.push_back(p);
      }
    const auto f = analysis::ParetoFront(a, b);
    for (size_t r = 0; r < f.size(); ++r)
      fronts.push_back({store::FrontKind::kSa, sa, static_cast<long>(r), q[f[r]](0), q[f[r]](1), sa,
                        a[f[r]], b[f[r]]});
  }
  if (auto r = store::ReplaceParetoGrid(st, grid); !r) return r;
  if (auto r = store::ReplaceParetoFronts(st, fronts); !r) return r;
  return st.Flush();
}

Expected<long> PlanIda(store::Store& st, const config::StagesSpec& s) {
  auto camp = st.Campaign();
  if (!camp) return Error{camp.error()};
  if (!*camp) return Error{"ida: no campaign in the database"};
  std::vector<std::pair<double, double>> designs = s.designs;
  std::string source = "config";
  if (designs.empty()) {
    // `pick` designs spread along the global front (ordered by O2), distinct in (gap, COR): the
    // simulated front when the fronts come from simulations only, else the surrogate's.
    const bool simulated = s.front_source == config::StagesSpec::FrontSource::kSimulations;
    std::vector<store::ParetoFrontRow> f;
    if (simulated) {
      auto d = store::DirectFront(st);
      if (!d) return Error{d.error()};
      f.assign(d->begin(), d->end());
    } else {
      auto p = store::ParetoFronts(st);
      if (!p) return Error{p.error()};
      f = std::move(p).value();
    }
    std::vector<std::pair<double, double>> all;
    std::set<std::pair<double, double>> seen;
    for (const store::ParetoFrontRow& r : f) {
      if (r.front != store::FrontKind::kGlobal) continue;
      const std::pair<double, double> d{r.gap_m, r.cor};
      if (seen.insert(d).second) all.push_back(d);
    }
    if (all.empty()) return Error{"ida: the Pareto front is empty: run the pareto stage first"};
    const size_t n = std::min<size_t>(static_cast<size_t>(s.pick), all.size());
    for (size_t k = 0; k < n; ++k)
      designs.push_back(all[n == 1 ? 0 : k * (all.size() - 1) / (n - 1)]);
    source = "pareto front";
  }
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  std::vector<store::RecordRow> chosen;
  for (const store::RecordRow& r : *recs)
    if (s.ida_records.empty() ||
        std::find(s.ida_records.begin(), s.ida_records.end(), r.name) != s.ida_records.end())
      chosen.push_back(r);
  if (chosen.empty())
    return Error{"ida: none of the records named in stages.ida.records is in the campaign"};
  // A design is its (gap, COR): ida_curves joins the runs to ida_designs on it, so one listed
  // twice would show each run twice.
  std::set<std::pair<double, double>> distinct;
  for (const auto& d : designs) {
    if (distinct.insert(d).second) continue;
    char b[96];
    std::snprintf(b, sizeof b, "ida: the design gap %g m, COR %g is listed twice", d.first,
                  d.second);
    return Error{b};
  }
  std::vector<store::IdaDesignRow> design_rows;
  for (size_t d = 0; d < designs.size(); ++d)
    design_rows.push_back({static_cast<long>(d), designs[d].first, designs[d].second, source});
  if (auto r = store::ReplaceIdaDesigns(st, design_rows); !r) return Error{r.error()};
  JobInserter jobs(st);
  const std::string prefix = JobIdPrefix(**camp);
  const std::string edp = s.fragility ? s.edp : "n_imp";
  for (size_t d = 0; d < designs.size(); ++d) {
    for (const store::RecordRow& rec : chosen) {
      std::vector<double> levels = s.ida_sa;
      if (s.hunt_fill) {
        // One more run per record and round, from what this record's curve shows so far;
        // nothing while one of its runs is still pending.
        auto open = store::OpenIdaJobs(st, designs[d].first, designs[d].second, rec.hash);
        if (!open) return Error{open.error()};
        if (*open != 0) continue;
        auto runs = store::IdaCurve(st, designs[d].first, designs[d].second, rec.hash);
        if (!runs) return Error{runs.error()};
        std::vector<std::pair<double, double>> pts;
        for (const store::IdaPoint& p : *runs) {
          const std::optional<double> v = store::EdpValue(p, edp);
          if (!v) return NotRecorded(edp);
          pts.emplace_back(p.sa_g, *v);
        }
        levels.clear();
        if (auto next = analysis::NextIntensity(pts, s.hunt)) levels.push_back(*next);
      }
      // Each level in the campaign's intensity measure: the record is scaled to it. The design
      // number is informative only: a stored job keeps the number it was first planned under,
      // and the design is identified by (gap, COR) (store/schema.sql.h, ida_curves).
      for (double level : levels)
        jobs.Add(StageJob(prefix, **camp, "ida", static_cast<long>(d),
                          s.hunt_fill ? "hunt_fill" : "ida", rec, designs[d].first,
                          designs[d].second, level));
    }
  }
  auto added = jobs.Finish();
  if (!added) return added;
  if (auto f = st.Flush(); !f) return Error{f.error()};
  return added;
}

namespace {

// RunFragility's pieces (docs/fragility.md).

constexpr double kIntervalLevel = 0.95;  // bootstrap intervals: 2.5th to 97.5th percentile

// One design's IDA records: each record's smoothed curve and its capacity at each threshold.
struct FragilityDesign {
  const store::IdaDesignRow* row = nullptr;
  std::vector<std::string> hashes;                        // its records, by hash
  std::vector<std::vector<double>> sa, edp;               // per record, Sa ascending; smoothed
  std::vector<double> levels;                             // every Sa level of its runs
  std::vector<std::vector<analysis::Capacity>> capacity;  // [record][threshold]
};

// The fits and surface of one design over the records `pick` (indices, repeats allowed).
struct DesignSurface {
  std::vector<std::optional<analysis::LognormalFit>> fits;  // per threshold
  std::vector<long> used, censored;
  std::vector<std::vector<std::optional<double>>> p;  // [threshold][Sa level]
  analysis::PartialVolume volume;
};

DesignSurface Surface(const FragilityDesign& d, const std::vector<double>& thr,
                      analysis::FitMethod method, const std::vector<size_t>& pick) {
  DesignSurface out;
  std::vector<analysis::Capacity> caps(pick.size());
  for (size_t j = 0; j < thr.size(); ++j) {
    for (size_t k = 0; k < pick.size(); ++k) caps[k] = d.capacity[pick[k]][j];
    long censored = 0;
    for (const auto& c : caps) censored += c.censored;
    out.used.push_back(static_cast<long>(caps.size()) - censored);
    out.censored.push_back(censored);
    auto fit = analysis::Fit(caps, method);
    std::vector<std::optional<double>> row(d.levels.size());
    if (fit)
      for (size_t i = 0; i < d.levels.size(); ++i)
        row[i] = analysis::FragilityAt(*fit, d.levels[i]);
    out.fits.push_back(fit ? std::optional<analysis::LognormalFit>(*fit) : std::nullopt);
    out.p.push_back(std::move(row));
  }
  out.volume = analysis::FittedSurfaceVolume(d.levels, thr, out.p);
  return out;
}

// The share of the records known at `sa` (their capacity lies below it, or their IDA reaches
// it) whose capacity is <= sa; none when no record is known there.
std::optional<double> Observed(const FragilityDesign& d, size_t j, double sa) {
  long known = 0, reached = 0;
  for (const auto& caps : d.capacity) {
    const analysis::Capacity& c = caps[j];
    if (!c.censored && c.im <= sa)
      ++known, ++reached;
    else if (c.im >= sa)
      ++known;
  }
  if (known == 0) return std::nullopt;
  return static_cast<double>(reached) / static_cast<double>(known);
}

std::string VolumeText(const store::DesignChoiceRow& c) {
  if (!c.fitted_volume) return "no volume (no fitted cell)";
  std::string t = "volume " + Num(*c.fitted_volume, 4);
  if (c.volume_lo) t += " [" + Num(*c.volume_lo, 4) + ", " + Num(*c.volume_hi, 4) + "]";
  return t + " over " + Num(100 * c.coverage.value_or(0), 4) + " % of the surface";
}

}  // namespace

Expected<bool> RunFragility(store::Store& st, const config::StagesSpec& s) {
  auto designs = store::IdaDesigns(st);
  if (!designs) return Error{designs.error()};
  if (designs->empty()) return Error{"fragility: no IDA designs: run the ida stage first"};
  auto curves = store::IdaCurves(st);
  if (!curves) return Error{curves.error()};
  const auto method = analysis::FitMethodFromName(s.method);
  if (!method) return Error{"fragility.method: must be mle or moments, not " + s.method};
  // Each record's curve in Sa order (IdaCurves orders by Sa within a design and record).
  std::vector<FragilityDesign> data;
  for (const store::IdaDesignRow& d : *designs) {
    FragilityDesign fd;
    fd.row = &d;
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> per_record;
    std::set<double> levels;
    for (const store::IdaPoint& p : *curves) {
      if (p.design != d.design) continue;
      const std::optional<double> v = store::EdpValue(p, s.edp);
      if (!v) return NotRecorded(s.edp);
      per_record[p.record_hash].first.push_back(p.sa_g);
      per_record[p.record_hash].second.push_back(*v);
      levels.insert(p.sa_g);
    }
    if (per_record.empty())
      return Error{"fragility: design " + std::to_string(d.design) + " has no IDA results"};
    for (auto& [hash, c] : per_record) {
      fd.hashes.push_back(hash);
      fd.sa.push_back(c.first);
      fd.edp.push_back(analysis::MovingAverage(c.second, s.window));
    }
    fd.levels.assign(levels.begin(), levels.end());
    data.push_back(std::move(fd));
  }
  // The thresholds: given, or inside the range the IDA reaches (common to every design, so
  // that their volumes integrate over the same EDP range).
  std::vector<double> thr = s.thresholds;
  if (thr.empty()) {
    std::vector<std::vector<double>> maxima;
    size_t n = 0;
    for (const FragilityDesign& d : data) {
      maxima.emplace_back();
      for (const auto& e : d.edp) maxima.back().push_back(*std::max_element(e.begin(), e.end()));
      n += d.edp.size();
    }
    auto t = analysis::AutomaticThresholds(maxima, s.threshold_levels);
    if (!t) return Error{t.error() + " (give stages.fragility.thresholds)"};
    thr = std::move(t).value();
    std::fprintf(stderr,
                 "fragility: thresholds from the IDA: %zu levels of %s from %s to %s (from the "
                 "10th percentile of the %zu records' largest smoothed %s to the highest that %d "
                 "records of every design reach, at most their 90th percentile)\n",
                 thr.size(), s.edp.c_str(), Num(thr.front(), 4).c_str(), Num(thr.back(), 4).c_str(),
                 n, s.edp.c_str(), analysis::kMinObserved);
  }
  for (FragilityDesign& d : data)
    for (size_t r = 0; r < d.sa.size(); ++r) {
      d.capacity.emplace_back();
      for (double t : thr) d.capacity.back().push_back(analysis::CapacityAt(d.sa[r], d.edp[r], t));
    }
  // The estimates on every record, then on each resample of the records. A resample draws from
  // the records of all designs at once (the same records are run on each), so the designs'
  // intervals come from the same resamples.
  std::vector<DesignSurface> surfaces;
  for (const FragilityDesign& d : data) {
    std::vector<size_t> all(d.hashes.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = k;
    surfaces.push_back(Surface(d, thr, *method, all));
  }
  std::set<std::string> hash_set;
  for (const FragilityDesign& d : data) hash_set.insert(d.hashes.begin(), d.hashes.end());
  const std::vector<std::string> hashes(hash_set.begin(), hash_set.end());
  // local[d][k]: the index among design d's records of record hashes[k], if it has it.
  std::vector<std::vector<std::optional<size_t>>> local(data.size());
  for (size_t d = 0; d < data.size(); ++d) {
    local[d].resize(hashes.size());
    for (size_t r = 0; r < data[d].hashes.size(); ++r)
      local[d][static_cast<size_t>(
          std::lower_bound(hashes.begin(), hashes.end(), data[d].hashes[r]) - hashes.begin())] = r;
  }
  const auto samples = analysis::BootstrapSamples(hashes.size(), s.bootstrap,
                                                  static_cast<std::uint64_t>(s.bootstrap_seed));
  // [design][threshold] medians and betas, [design] volumes, over the resamples.
  std::vector<std::vector<std::vector<double>>> medians(data.size()), betas(data.size());
  std::vector<std::vector<double>> volumes(data.size());
  std::vector<long> smallest(data.size(), 0);  // resamples in which the design's is the least
  long decided = 0;                            // resamples that compare the designs
  for (size_t d = 0; d < data.size(); ++d) {
    medians[d].resize(thr.size());
    betas[d].resize(thr.size());
  }
  for (const auto& sample : samples) {
    // The designs with a volume on all records are compared in the resamples where each of
    // them has one (a design that loses its volume in a resample is not beaten by the others).
    std::optional<size_t> least;
    std::optional<double> least_volume;
    bool comparable = true;
    for (size_t d = 0; d < data.size(); ++d) {
      std::vector<size_t> pick;
      for (size_t k : sample)
        if (const auto r = local[d][k]) pick.push_back(*r);
      const DesignSurface b = Surface(data[d], thr, *method, pick);
      for (size_t j = 0; j < thr.size(); ++j)
        if (b.fits[j]) {
          medians[d][j].push_back(b.fits[j]->median);
          betas[d][j].push_back(b.fits[j]->beta);
        }
      if (b.volume.volume) volumes[d].push_back(*b.volume.volume);
      if (!surfaces[d].volume.volume) continue;
      if (!b.volume.volume)
        comparable = false;
      else if (!least_volume || *b.volume.volume < *least_volume)
        least = d, least_volume = *b.volume.volume;
    }
    if (comparable && least) ++smallest[*least], ++decided;
  }
  std::vector<store::FragilityRow> fits;
  std::vector<store::FragilitySurfaceRow> surface_rows;
  std::vector<store::DesignChoiceRow> choice;
  for (size_t d = 0; d < data.size(); ++d) {
    const FragilityDesign& fd = data[d];
    const DesignSurface& sf = surfaces[d];
    int fitted = 0;
    for (size_t j = 0; j < thr.size(); ++j) {
      store::FragilityRow f;
      f.design = fd.row->design;
      f.threshold = thr[j];
      f.method = s.method;
      f.used = sf.used[j];
      f.censored = sf.censored[j];
      if (sf.fits[j]) {
        ++fitted;
        f.median_sa = sf.fits[j]->median;
        f.beta = sf.fits[j]->beta;
        const auto m = analysis::PercentileInterval(medians[d][j], s.bootstrap, kIntervalLevel);
        const auto b = analysis::PercentileInterval(betas[d][j], s.bootstrap, kIntervalLevel);
        if (m) f.median_lo = m->lo, f.median_hi = m->hi;
        if (b) f.beta_lo = b->lo, f.beta_hi = b->hi;
      }
      fits.push_back(std::move(f));
      for (size_t i = 0; i < fd.levels.size(); ++i)
        surface_rows.push_back(
            {fd.row->design, thr[j], fd.levels[i], sf.p[j][i], Observed(fd, j, fd.levels[i])});
    }
    store::DesignChoiceRow c;
    c.design = fd.row->design;
    c.gap_m = fd.row->gap_m;
    c.cor = fd.row->cor;
    c.fitted_volume = sf.volume.volume;
    c.coverage = sf.volume.coverage;
    c.resamples = static_cast<long>(volumes[d].size());
    if (decided > 0 && sf.volume.volume)
      c.smallest_share = static_cast<double>(smallest[d]) / static_cast<double>(decided);
    if (sf.volume.volume)
      if (const auto v = analysis::PercentileInterval(volumes[d], s.bootstrap, kIntervalLevel))
        c.volume_lo = v->lo, c.volume_hi = v->hi;
    choice.push_back(c);
    std::fprintf(stderr,
                 "fragility: design %ld (gap %s mm, COR %s): %d of %zu thresholds fitted; %s\n",
                 c.design, Num(c.gap_m * 1e3, 4).c_str(), Num(c.cor, 4).c_str(), fitted, thr.size(),
                 VolumeText(c).c_str());
  }
  // The smallest volume among the designs that have one; its interval against the others'.
  std::optional<size_t> best;
  for (size_t d = 0; d < choice.size(); ++d)
    if (choice[d].fitted_volume &&
        (!best || *choice[d].fitted_volume < *choice[*best].fitted_volume))
      best = d;
  if (!best) {
    std::fprintf(stderr,
                 "fragility: no design has a fitted cell, so none is chosen: lower the "
                 "thresholds or extend the IDA's Sa range\n");
  } else {
    store::DesignChoiceRow& w = choice[*best];
    w.chosen = true;
    std::string overlapping;
    bool any = false;
    for (size_t d = 0; d < choice.size(); ++d) {
      store::DesignChoiceRow& c = choice[d];
      if (d == *best || !w.volume_lo || !c.volume_lo) continue;
      c.overlaps = *c.volume_lo <= *w.volume_hi && *w.volume_lo <= *c.volume_hi;
      if (*c.overlaps) overlapping += (any ? ", " : "") + std::to_string(c.design);
      any = any || *c.overlaps;
      w.overlaps = any;
    }
    std::fprintf(stderr, "fragility: design %ld chosen: %s", w.design, VolumeText(w).c_str());
    if (!w.volume_lo)
      std::fprintf(stderr, " (no interval: bootstrap 0, or too few resamples fitted)");
    else if (any)
      std::fprintf(stderr, "; its %g %% interval overlaps that of design %s", 100 * kIntervalLevel,
                   overlapping.c_str());
    else
      std::fprintf(stderr, "; no other design's %g %% interval overlaps it", 100 * kIntervalLevel);
    if (w.smallest_share)
      std::fprintf(stderr,
                   "; it has the smallest volume in %s %% of the %ld resamples that compare the "
                   "designs (each draws the same records for every design)",
                   Num(100 * *w.smallest_share, 4).c_str(), decided);
    std::fprintf(stderr, "\n");
    double lo = 1, hi = 0;
    for (const auto& c : choice)
      if (c.fitted_volume) lo = std::min(lo, *c.coverage), hi = std::max(hi, *c.coverage);
    if (hi - lo > 1e-12)
      std::fprintf(stderr,
                   "fragility: the volumes cover from %s to %s %% of their surfaces: a design "
                   "whose records reach fewer thresholds has fewer cells to sum\n",
                   Num(100 * lo, 4).c_str(), Num(100 * hi, 4).c_str());
  }
  if (auto r = store::ReplaceFragilityFits(st, fits); !r) return r;
  if (auto r = store::ReplaceFragilitySurface(st, surface_rows); !r) return r;
  if (auto r = store::ReplaceDesignChoice(st, choice); !r) return r;
  return st.Flush();
}

}  // namespace vida::scheduler
