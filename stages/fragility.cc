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
  std::vector<std::vector<double>> volumes;                      // [design][resample]
  std::vector<long> smallest;  // resamples in which the design's volume is the least
  long decided = 0;            // resamples that compare the designs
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
                   const config::StagesSpec& s) {
  std::set<std::string> hash_set;
  for (const FragilityDesign& d : data) hash_set.insert(d.hashes.begin(), d.hashes.end());
  const std::vector<std::string> hashes(hash_set.begin(), hash_set.end());
  const auto local = LocalIndices(data, hashes);
  const auto samples = analysis::BootstrapSamples(hashes.size(), s.bootstrap,
                                                  static_cast<std::uint64_t>(s.bootstrap_seed));
  Resampled out;
  out.medians.assign(data.size(), std::vector<std::vector<double>>(thr.size()));
  out.betas.assign(data.size(), std::vector<std::vector<double>>(thr.size()));
  out.volumes.resize(data.size());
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
      const DesignSurface b = Surface(data[d], thr, method, pick);
      for (size_t j = 0; j < thr.size(); ++j)
        if (b.fits[j]) {
          out.medians[d][j].push_back(b.fits[j]->median);
          out.betas[d][j].push_back(b.fits[j]->beta);
        }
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
};

// Design d's fits (with their intervals), surface and volume, appended to `out`; its line on
// stderr.
void AddDesignRows(size_t d, const FragilityDesign& fd, const DesignSurface& sf,
                   const std::vector<double>& thr, const Resampled& rs, const config::StagesSpec& s,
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
    }
    out->fits.push_back(std::move(f));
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
  c.resamples = static_cast<long>(rs.volumes[d].size());
  if (rs.decided > 0 && sf.volume.volume)
    c.smallest_share = static_cast<double>(rs.smallest[d]) / static_cast<double>(rs.decided);
  if (sf.volume.volume)
    if (const auto v = analysis::PercentileInterval(rs.volumes[d], s.bootstrap, kIntervalLevel))
      c.volume_lo = v->lo, c.volume_hi = v->hi;
  out->choice.push_back(c);
  std::fprintf(stderr,
               "fragility: design %ld (gap %s mm, COR %s): %d of %zu thresholds fitted; %s\n",
               c.design, Num(c.gap_m * 1e3, 4).c_str(), Num(c.cor, 4).c_str(), fitted, thr.size(),
               VolumeText(c).c_str());
}

// The line that says which design is chosen (`w`, of the resamples `decided`), whether another's
// interval overlaps its own (`overlapping`: their numbers), and how often it was the least.
void PrintChoice(const store::DesignChoiceRow& w, bool any, const std::string& overlapping,
                 long decided) {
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
}

// Chooses the design of the smallest volume among those that have one, and marks the designs
// whose interval overlaps its own; said on stderr.
void Choose(std::vector<store::DesignChoiceRow>& choice, long decided) {
  std::optional<size_t> best;
  for (size_t d = 0; d < choice.size(); ++d)
    if (choice[d].fitted_volume &&
        (!best || *choice[d].fitted_volume < *choice[*best].fitted_volume))
      best = d;
  if (!best) {
    std::fprintf(stderr,
                 "fragility: no design has a fitted cell, so none is chosen: lower the "
                 "thresholds or extend the IDA's Sa range\n");
    return;
  }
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
  PrintChoice(w, any, overlapping, decided);
  double lo = 1, hi = 0;
  for (const auto& c : choice)
    if (c.fitted_volume) lo = std::min(lo, *c.coverage), hi = std::max(hi, *c.coverage);
  if (hi - lo > 1e-12)
    std::fprintf(stderr,
                 "fragility: the volumes cover from %s to %s %% of their surfaces: a design "
                 "whose records reach fewer thresholds has fewer cells to sum\n",
                 Num(100 * lo, 4).c_str(), Num(100 * hi, 4).c_str());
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
  auto data = DesignCurves(*designs, *curves, s);
  if (!data) return Error{data.error()};
  auto thr = Thresholds(*data, s);
  if (!thr) return Error{thr.error()};
  AddCapacities(data.value(), *thr);
  // The estimates on every record, then on each resample of the records.
  std::vector<DesignSurface> surfaces;
  for (const FragilityDesign& d : *data) {
    std::vector<size_t> all(d.hashes.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = k;
    surfaces.push_back(Surface(d, *thr, *method, all));
  }
  const Resampled rs = Resample(*data, *thr, *method, surfaces, s);
  FragilityRows rows;
  for (size_t d = 0; d < data->size(); ++d)
    AddDesignRows(d, (*data)[d], surfaces[d], *thr, rs, s, &rows);
  Choose(rows.choice, rs.decided);
  if (auto r = store::ReplaceFragilityFits(st, rows.fits); !r) return r;
  if (auto r = store::ReplaceFragilitySurface(st, rows.surface); !r) return r;
  if (auto r = store::ReplaceDesignChoice(st, rows.choice); !r) return r;
  return st.Flush();
}

}  // namespace vida::stages
