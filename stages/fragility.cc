#include "stages/fragility.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "engine/analysis/fragility.h"
#include "engine/analysis/risk.h"
#include "engine/common/format.h"
#include "stages/ida.h"
#include "store/reads.h"
#include "store/stage_tables.h"

namespace vida::stages {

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
  double sa_lo = 0, sa_hi = 0;  // the intensities the volume spans
  // The joint fit failed, or put a beta on its lower bound (every capacity equal).
  bool degenerate = false;
  std::vector<std::optional<double>> rate;  // per threshold: annual rate at the site (hazard)
};

// The thresholds of a design are fitted together (analysis::FitCoherent: one beta, medians
// non-decreasing), so its curves never cross.
// The volume spans `sa_range` when given (its ends and the levels inside it, each fit evaluated
// there), else the design's levels.
DesignSurface Surface(const FragilityDesign& d, const std::vector<double>& thr,
                      analysis::FitMethod method, const std::vector<size_t>& pick,
                      const analysis::HazardCurve* hazard,
                      const std::optional<std::pair<double, double>>& sa_range) {
  DesignSurface out;
  std::vector<std::vector<analysis::Capacity>> caps(thr.size(),
                                                    std::vector<analysis::Capacity>(pick.size()));
  for (size_t j = 0; j < thr.size(); ++j) {
    long censored = 0;
    for (size_t k = 0; k < pick.size(); ++k) {
      caps[j][k] = d.capacity[pick[k]][j];
      censored += caps[j][k].censored;
    }
    out.used.push_back(static_cast<long>(pick.size()) - censored);
    out.censored.push_back(censored);
  }
  auto fits = analysis::FitCoherent(caps, method);
  out.degenerate = !fits;
  out.fits = fits ? std::move(fits).value()
                  : std::vector<std::optional<analysis::LognormalFit>>(thr.size());
  for (size_t j = 0; j < thr.size(); ++j) {
    const auto& fit = out.fits[j];
    if (fit && !(fit->beta > 1e-4 * (1 + 1e-9))) out.degenerate = true;
    std::vector<std::optional<double>> row(d.levels.size());
    if (fit)
      for (size_t i = 0; i < d.levels.size(); ++i)
        row[i] = analysis::FragilityAt(*fit, d.levels[i]);
    out.p.push_back(std::move(row));
    out.rate.push_back(hazard && fit ? std::optional<double>(analysis::ExceedanceRate(
                                           *hazard, fit->median, fit->beta))
                                     : std::nullopt);
  }
  if (!sa_range) {
    out.volume = analysis::FittedSurfaceVolume(d.levels, thr, out.p);
    out.sa_lo = d.levels.empty() ? 0 : d.levels.front();
    out.sa_hi = d.levels.empty() ? 0 : d.levels.back();
    return out;
  }
  std::vector<double> grid{sa_range->first};
  for (double sa : d.levels)
    if (sa > sa_range->first && sa < sa_range->second) grid.push_back(sa);
  grid.push_back(sa_range->second);
  std::vector<std::vector<std::optional<double>>> p(
      thr.size(), std::vector<std::optional<double>>(grid.size()));
  for (size_t j = 0; j < thr.size(); ++j)
    if (out.fits[j])
      for (size_t i = 0; i < grid.size(); ++i)
        p[j][i] = analysis::FragilityAt(*out.fits[j], grid[i]);
  out.volume = analysis::FittedSurfaceVolume(grid, thr, p);
  out.sa_lo = sa_range->first;
  out.sa_hi = sa_range->second;
  return out;
}

// The sum of a design's annual rates over the thresholds `common` (none if one has no rate).
std::optional<double> SummedRate(const DesignSurface& sf, const std::vector<size_t>& common) {
  if (common.empty()) return std::nullopt;
  double sum = 0;
  for (size_t j : common) {
    if (!sf.rate[j]) return std::nullopt;
    sum += *sf.rate[j];
  }
  return sum;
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
  t += " over " + Num(100 * c.coverage.value_or(0), 4) + " % of the surface";
  if (c.sa_lo && c.sa_hi) t += " (Sa " + Num(*c.sa_lo, 4) + " to " + Num(*c.sa_hi, 4) + ")";
  if (c.mean_probability) t += ", mean P " + Num(*c.mean_probability, 3) + " where fitted";
  return t;
}

// Each IDA design's records: their curves in Sa order (IdaCurves orders by Sa within a design
// and record), the EDP smoothed by a moving average of stages.fragility.window. REQUIRES:
// `designs` outlives the result (each FragilityDesign points at its row).
Expected<std::vector<FragilityDesign>> DesignCurves(const std::vector<store::IdaDesignRow>& designs,
                                                    const std::vector<store::IdaPoint>& curves,
                                                    const config::StagesSpec& s) {
  std::vector<FragilityDesign> data;
  for (const store::IdaDesignRow& d : designs) {
    FragilityDesign fd;
    fd.row = &d;
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> per_record;
    std::set<double> levels;
    for (const store::IdaPoint& p : curves) {
      if (p.design != d.design) continue;
      const std::optional<double> v = store::EdpValue(p, s.edp);
      if (!v) return EdpNotRecorded(s.edp);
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
  return data;
}

// The thresholds: given, or inside the range the IDA reaches (common to every design, so that
// their volumes integrate over the same EDP range), said on stderr.
Expected<std::vector<double>> Thresholds(const std::vector<FragilityDesign>& data,
                                         const config::StagesSpec& s) {
  if (!s.thresholds.empty()) return s.thresholds;
  std::vector<std::vector<double>> maxima;
  size_t n = 0;
  for (const FragilityDesign& d : data) {
    maxima.emplace_back();
    for (const auto& e : d.edp) maxima.back().push_back(*std::max_element(e.begin(), e.end()));
    n += d.edp.size();
  }
  auto t = analysis::AutomaticThresholds(maxima, s.threshold_levels);
  if (!t) return Error{t.error() + " (give stages.fragility.thresholds)"};
  const std::vector<double>& thr = *t;
  std::fprintf(stderr,
               "fragility: thresholds from the IDA: %zu levels of %s from %s to %s (from the "
               "10th percentile of the %zu records' largest smoothed %s to the highest that %d "
               "records of every design reach, at most their 90th percentile)\n",
               thr.size(), s.edp.c_str(), Num(thr.front(), 4).c_str(), Num(thr.back(), 4).c_str(),
               n, s.edp.c_str(), analysis::kMinObserved);
  return t;
}

// Each record's capacity at each threshold (FragilityDesign::capacity).
void AddCapacities(std::vector<FragilityDesign>& data, const std::vector<double>& thr) {
  for (FragilityDesign& d : data)
    for (size_t r = 0; r < d.sa.size(); ++r) {
      d.capacity.emplace_back();
      for (double t : thr) d.capacity.back().push_back(analysis::CapacityAt(d.sa[r], d.edp[r], t));
    }
}

// What the resamples of the records give each design: its medians and betas per threshold, its
// volumes, and how often its volume is the least among the designs compared.
struct Resampled {
  std::vector<std::vector<std::vector<double>>> medians, betas;  // [design][threshold][resample]
  std::vector<std::vector<std::vector<double>>> rates;           // [design][threshold][resample]
  std::vector<std::vector<double>> volumes;                      // [design][resample]
  std::vector<std::vector<double>> risks;  // [design][resample]: SummedRate over the common
  std::vector<long> degenerate;            // resamples left out of the fits' intervals
  std::vector<long> smallest;              // resamples in which the design's volume is the least
  long decided = 0;                        // resamples that compare the designs
};

// local[d][k]: the index among design d's records of record hashes[k], if it has it.
std::vector<std::vector<std::optional<size_t>>> LocalIndices(
    const std::vector<FragilityDesign>& data, const std::vector<std::string>& hashes) {
  std::vector<std::vector<std::optional<size_t>>> local(data.size());
  for (size_t d = 0; d < data.size(); ++d) {
    local[d].resize(hashes.size());
    for (size_t r = 0; r < data[d].hashes.size(); ++r)
      local[d][static_cast<size_t>(
          std::lower_bound(hashes.begin(), hashes.end(), data[d].hashes[r]) - hashes.begin())] = r;
  }
  return local;
}

// The estimates on each of stages.fragility.bootstrap resamples of the records. A resample draws
// from the records of all designs at once (the same records are run on each), so the designs'
// intervals come from the same resamples. `surfaces`: each design's on every record.
Resampled Resample(const std::vector<FragilityDesign>& data, const std::vector<double>& thr,
                   analysis::FitMethod method, const std::vector<DesignSurface>& surfaces,
                   const config::StagesSpec& s, const analysis::HazardCurve* hazard,
                   const std::vector<size_t>& common) {
  std::set<std::string> hash_set;
  for (const FragilityDesign& d : data) hash_set.insert(d.hashes.begin(), d.hashes.end());
  const std::vector<std::string> hashes(hash_set.begin(), hash_set.end());
  const auto local = LocalIndices(data, hashes);
  const auto samples = analysis::BootstrapSamples(hashes.size(), s.bootstrap,
                                                  static_cast<std::uint64_t>(s.bootstrap_seed));
  Resampled out;
  out.medians.assign(data.size(), std::vector<std::vector<double>>(thr.size()));
  out.betas.assign(data.size(), std::vector<std::vector<double>>(thr.size()));
  out.rates.assign(data.size(), std::vector<std::vector<double>>(thr.size()));
  out.volumes.resize(data.size());
  out.risks.resize(data.size());
  out.degenerate.assign(data.size(), 0);
  out.smallest.assign(data.size(), 0);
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
      const DesignSurface b = Surface(data[d], thr, method, pick, hazard, s.sa_range);
      // A degenerate resample is counted, never averaged into the fits' intervals.
      if (b.degenerate) ++out.degenerate[d];
      for (size_t j = 0; j < thr.size() && !b.degenerate; ++j)
        if (b.fits[j]) {
          out.medians[d][j].push_back(b.fits[j]->median);
          out.betas[d][j].push_back(b.fits[j]->beta);
          if (b.rate[j]) out.rates[d][j].push_back(*b.rate[j]);
        }
      if (const auto r = SummedRate(b, common); r && !b.degenerate) out.risks[d].push_back(*r);
      if (b.volume.volume) out.volumes[d].push_back(*b.volume.volume);
      if (!surfaces[d].volume.volume) continue;
      if (!b.volume.volume)
        comparable = false;
      else if (!least_volume || *b.volume.volume < *least_volume)
        least = d, least_volume = *b.volume.volume;
    }
    if (comparable && least) ++out.smallest[*least], ++out.decided;
  }
  return out;
}

// The rows RunFragility stores.
struct FragilityRows {
  std::vector<store::FragilityRow> fits;
  std::vector<store::FragilitySurfaceRow> surface;
  std::vector<store::DesignChoiceRow> choice;
  std::vector<store::RiskRow> risk;
  // The interval of each design's ranking value (volume, or summed annual rate), as choice.
  std::vector<std::optional<analysis::Interval>> rank_interval;
};

// Design d's annual rate of exceeding threshold j at the site, with its interval.
store::RiskRow Risk(size_t d, size_t j, const FragilityDesign& fd, const DesignSurface& sf,
                    const std::vector<double>& thr, const Resampled& rs,
                    const config::StagesSpec& s) {
  store::RiskRow r;
  r.design = fd.row->design;
  r.threshold = thr[j];
  if (!sf.rate[j]) return r;
  r.annual_rate = *sf.rate[j];
  r.return_period_years = analysis::ReturnPeriod(*r.annual_rate);
  r.p_50_years = analysis::ProbabilityInYears(*r.annual_rate, 50);
  if (const auto i = analysis::PercentileInterval(rs.rates[d][j], s.bootstrap, kIntervalLevel)) {
    r.rate_lo = i->lo, r.rate_hi = i->hi;
    r.p_50_lo = analysis::ProbabilityInYears(i->lo, 50);
    r.p_50_hi = analysis::ProbabilityInYears(i->hi, 50);
  }
  return r;
}

// Design d's fits (with their intervals), surface and volume, appended to `out`; its line on
// stderr.
void AddDesignRows(size_t d, const FragilityDesign& fd, const DesignSurface& sf,
                   const std::vector<double>& thr, const Resampled& rs, const config::StagesSpec& s,
                   const std::vector<size_t>& common, bool by_risk, bool hazard,
                   FragilityRows* out) {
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
      const auto m = analysis::PercentileInterval(rs.medians[d][j], s.bootstrap, kIntervalLevel);
      const auto b = analysis::PercentileInterval(rs.betas[d][j], s.bootstrap, kIntervalLevel);
      if (m) f.median_lo = m->lo, f.median_hi = m->hi;
      if (b) f.beta_lo = b->lo, f.beta_hi = b->hi;
      f.biased = sf.fits[j]->biased;
      f.degenerate = rs.degenerate[d];
    }
    out->fits.push_back(std::move(f));
    if (hazard) out->risk.push_back(Risk(d, j, fd, sf, thr, rs, s));
    for (size_t i = 0; i < fd.levels.size(); ++i)
      out->surface.push_back(
          {fd.row->design, thr[j], fd.levels[i], sf.p[j][i], Observed(fd, j, fd.levels[i])});
  }
  store::DesignChoiceRow c;
  c.design = fd.row->design;
  c.gap_m = fd.row->gap_m;
  c.cor = fd.row->cor;
  c.fitted_volume = sf.volume.volume;
  c.coverage = sf.volume.coverage;
  c.mean_probability = sf.volume.mean_probability();
  c.sa_lo = sf.sa_lo;
  c.sa_hi = sf.sa_hi;
  c.resamples = static_cast<long>(rs.volumes[d].size());
  if (rs.decided > 0 && sf.volume.volume)
    c.smallest_share = static_cast<double>(rs.smallest[d]) / static_cast<double>(rs.decided);
  if (sf.volume.volume)
    if (const auto v = analysis::PercentileInterval(rs.volumes[d], s.bootstrap, kIntervalLevel))
      c.volume_lo = v->lo, c.volume_hi = v->hi;
  c.choose_by = by_risk ? "risk" : "volume";
  c.annual_rate = SummedRate(sf, common);
  out->rank_interval.push_back(
      by_risk
          ? (c.annual_rate ? analysis::PercentileInterval(rs.risks[d], s.bootstrap, kIntervalLevel)
                           : std::nullopt)
          : (c.volume_lo ? std::optional<analysis::Interval>({*c.volume_lo, *c.volume_hi, 0})
                         : std::nullopt));
  out->choice.push_back(c);
  std::fprintf(stderr,
               "fragility: design %ld (gap %s mm, COR %s): %d of %zu thresholds fitted; %s\n",
               c.design, Num(c.gap_m * 1e3, 4).c_str(), Num(c.cor, 4).c_str(), fitted, thr.size(),
               VolumeText(c).c_str());
}

// What a design is ranked by: its volume, or its annual rate summed over the common thresholds.
std::optional<double> RankValue(const store::DesignChoiceRow& c) {
  return c.choose_by == std::optional<std::string>("risk") ? c.annual_rate : c.fitted_volume;
}

std::string RankText(const store::DesignChoiceRow& c) {
  if (c.choose_by != std::optional<std::string>("risk")) return VolumeText(c);
  if (!c.annual_rate) return "no annual rate (a common threshold without a fit)";
  return "annual rate " + Num(*c.annual_rate, 4) + " /year summed over the common thresholds";
}

// Why the least design `w` (index best) may not be chosen, or "" when it may: too little of its
// surface fitted, no interval, or an interval that overlaps another design's. Marks `overlaps`.
std::string Doubt(std::vector<store::DesignChoiceRow>& choice,
                  const std::vector<std::optional<analysis::Interval>>& iv, size_t best,
                  double min_coverage) {
  store::DesignChoiceRow& w = choice[best];
  std::string overlapping;
  for (size_t d = 0; d < choice.size(); ++d) {
    if (d == best || !iv[best] || !iv[d]) continue;
    choice[d].overlaps = iv[d]->lo <= iv[best]->hi && iv[best]->lo <= iv[d]->hi;
    if (*choice[d].overlaps)
      overlapping += (overlapping.empty() ? "" : ", ") + std::to_string(choice[d].design);
    w.overlaps = w.overlaps.value_or(false) || *choice[d].overlaps;
  }
  const std::string who =
      "design " + std::to_string(w.design) + " (the least, " + RankText(w) + ")";
  if (w.coverage.value_or(0) < min_coverage)
    return who + " rests on " + Num(100 * w.coverage.value_or(0), 3) +
           " % of its surface, below stages.fragility.min_coverage (" + Num(100 * min_coverage, 3) +
           " %): too few thresholds fitted to compare it";
  if (!iv[best]) return who + " has no interval (bootstrap 0, or too few resamples fitted)";
  if (!overlapping.empty())
    return who + ": its " + Num(100 * kIntervalLevel, 3) + " % interval overlaps that of design " +
           overlapping + ": these records do not separate them";
  return "";
}

// Chooses the design of the least ranking value among those that have one -- when it rests on
// enough of its surface and its interval overlaps no other design's; else the decision is none,
// with the reason on every row. Said on stderr.
void Choose(FragilityRows& rows, long decided, double min_coverage) {
  std::vector<store::DesignChoiceRow>& choice = rows.choice;
  std::optional<size_t> best;
  for (size_t d = 0; d < choice.size(); ++d)
    if (RankValue(choice[d]) && (!best || *RankValue(choice[d]) < *RankValue(choice[*best])))
      best = d;
  std::string doubt = best ? Doubt(choice, rows.rank_interval, *best, min_coverage)
                           : "no design has a " +
                                 std::string(choice.empty() ? "fit" : "ranking value") +
                                 ": lower the thresholds or extend the IDA's Sa range";
  if (!doubt.empty()) {
    for (store::DesignChoiceRow& c : choice) c.decision = "none", c.reason = doubt;
    std::fprintf(stderr, "fragility: no design is chosen: %s\n", doubt.c_str());
    return;
  }
  store::DesignChoiceRow& w = choice[*best];
  w.chosen = true;
  w.decision = "chosen";
  std::fprintf(stderr,
               "fragility: design %ld chosen: %s; no other design's %g %% interval overlaps it",
               w.design, RankText(w).c_str(), 100 * kIntervalLevel);
  if (w.smallest_share)
    std::fprintf(stderr,
                 "; it has the smallest volume in %s %% of the %ld resamples that compare the "
                 "designs (each draws the same records for every design)",
                 Num(100 * *w.smallest_share, 4).c_str(), decided);
  std::fprintf(stderr, "\n");
}

// The thresholds fitted for every design that has a volume: a design's risk sums over these.
std::vector<size_t> CommonThresholds(const std::vector<DesignSurface>& surfaces, size_t n) {
  std::vector<size_t> common;
  for (size_t j = 0; j < n; ++j) {
    bool all = true, any = false;
    for (const DesignSurface& sf : surfaces) {
      if (!sf.volume.volume) continue;
      any = true;
      all = all && sf.fits[j].has_value();
    }
    if (all && any) common.push_back(j);
  }
  return common;
}

// The site's hazard stored with the campaign, or none.
Expected<std::optional<analysis::HazardCurve>> SiteHazard(store::Store& st) {
  auto points = store::HazardCurvePoints(st);
  if (!points) return Error{points.error()};
  if (points->empty()) return std::optional<analysis::HazardCurve>{};
  std::vector<double> sa, rate;
  for (const store::HazardPoint& p : *points) sa.push_back(p.sa_g), rate.push_back(p.annual_rate);
  auto h = analysis::HazardCurve::Make(sa, rate);
  if (!h) return Error{st.path() + ": hazard_curve: " + h.error()};
  return std::optional<analysis::HazardCurve>(std::move(h).value());
}

}  // namespace

Status RunFragility(store::Store& st, const config::StagesSpec& s) {
  auto designs = store::IdaDesigns(st);
  if (!designs) return Error{designs.error()};
  if (designs->empty()) return Error{"fragility: no IDA designs: run the ida stage first"};
  auto curves = store::IdaCurves(st);
  if (!curves) return Error{curves.error()};
  const auto method = analysis::FitMethodFromName(s.method);
  if (!method) return Error{"fragility.method: must be mle or moments, not " + s.method};
  auto hazard = SiteHazard(st);
  if (!hazard) return Error{hazard.error()};
  const analysis::HazardCurve* h = *hazard ? &**hazard : nullptr;
  if (s.choose_by == "risk" && !h)
    return Error{"fragility.choose_by: risk needs the site's hazard (`hazard:` in the campaign)",
                 ErrorCode::kBadInput};
  const bool by_risk = s.choose_by.empty() ? h != nullptr : s.choose_by == "risk";
  auto data = DesignCurves(*designs, *curves, s);
  if (!data) return Error{data.error()};
  auto thr = Thresholds(*data, s);
  if (!thr) return Error{"fragility: " + s.edp + ": " + thr.error(), thr.code()};
  AddCapacities(data.value(), *thr);
  // The estimates on every record, then on each resample of the records.
  std::vector<DesignSurface> surfaces;
  for (const FragilityDesign& d : *data) {
    std::vector<size_t> all(d.hashes.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = k;
    surfaces.push_back(Surface(d, *thr, *method, all, h, s.sa_range));
  }
  const std::vector<size_t> common = CommonThresholds(surfaces, thr->size());
  const Resampled rs = Resample(*data, *thr, *method, surfaces, s, h, common);
  FragilityRows rows;
  for (size_t d = 0; d < data->size(); ++d)
    AddDesignRows(d, (*data)[d], surfaces[d], *thr, rs, s, common, by_risk, h != nullptr, &rows);
  Choose(rows, rs.decided, s.min_coverage);
  VIDA_RETURN_IF_ERROR(store::ReplaceFragilityFits(st, rows.fits));
  VIDA_RETURN_IF_ERROR(store::ReplaceFragilitySurface(st, rows.surface));
  VIDA_RETURN_IF_ERROR(store::ReplaceDesignChoice(st, rows.choice));
  if (h) VIDA_RETURN_IF_ERROR(store::ReplaceRisk(st, rows.risk));
  return st.Flush();
}

}  // namespace vida::stages
