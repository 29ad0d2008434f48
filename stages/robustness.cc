#include "stages/robustness.h"

#include <algorithm>
#include <map>
#include <optional>
#include <utility>

namespace vida::stages {

std::optional<double> Score(const store::DesignChoiceRow& d, double min_coverage) {
  if (d.coverage && *d.coverage < min_coverage) return std::nullopt;
  return ScoreKind(d) == "risk" ? d.annual_rate : d.fitted_volume;
}

std::string ScoreKind(const store::DesignChoiceRow& d) {
  return d.choose_by.value_or("volume") == "risk" ? "risk" : "volume";
}

std::optional<std::pair<double, double>> Leader(const VariantDecision& v) {
  std::optional<std::pair<double, double>> best;
  std::optional<double> least;
  for (const store::DesignChoiceRow& d : v.designs) {
    const std::optional<double> s = Score(d, v.min_coverage);
    if (s && (!least || *s < *least)) least = s, best = std::pair{d.gap_m, d.cor};
  }
  return best;
}

std::vector<store::RobustnessRow> DecisionRobustness(const std::vector<VariantDecision>& variants) {
  using Design = std::pair<double, double>;
  std::map<Design, std::string> chosen_by;  // ordered by gap, then COR
  for (const VariantDecision& v : variants)
    for (const store::DesignChoiceRow& d : v.designs)
      if (d.chosen) {
        std::string& by = chosen_by[{d.gap_m, d.cor}];
        by += (by.empty() ? "" : ", ") + v.variant;
      }
  std::map<Design, bool> candidates;
  for (const auto& [d, by] : chosen_by) candidates[d] = true;
  for (const VariantDecision& v : variants)
    if (auto lead = Leader(v)) candidates[*lead] = true;
  // And every design that every variant scores (a variants campaign runs each variant's choice
  // and leader under all the others): it may cost less at worst than any choice, and it takes
  // no variant out of the comparison.
  std::map<Design, size_t> scored;
  for (const VariantDecision& v : variants)
    for (const store::DesignChoiceRow& d : v.designs)
      if (Score(d, v.min_coverage)) ++scored[{d.gap_m, d.cor}];
  for (const auto& [d, count] : scored)
    if (count == variants.size()) candidates[d] = true;
  if (candidates.empty())
    for (const VariantDecision& v : variants)
      for (const store::DesignChoiceRow& d : v.designs)
        if (Score(d, v.min_coverage)) candidates[{d.gap_m, d.cor}] = true;
  std::vector<store::RobustnessRow> rows;
  for (const auto& [design, unused] : candidates) {
    (void)unused;
    for (const VariantDecision& v : variants) {
      store::RobustnessRow r;
      r.gap_m = design.first;
      r.cor = design.second;
      r.variant = v.variant;
      r.score_kind = v.designs.empty() ? "volume" : ScoreKind(v.designs.front());
      // The best the variant allows among the designs it scores, and this design's place.
      std::optional<double> best;
      for (const store::DesignChoiceRow& d : v.designs) {
        const std::optional<double> s = Score(d, v.min_coverage);
        if (s && (!best || *s < *best)) best = s;
        if (d.gap_m == design.first && d.cor == design.second) r.score = s;
      }
      if (r.score) {
        long better = 0;
        for (const store::DesignChoiceRow& d : v.designs) {
          const std::optional<double> s = Score(d, v.min_coverage);
          if (s && *s < *r.score) ++better;
        }
        r.rank = better + 1;
        if (*best > 0)
          r.regret = (*r.score - *best) / *best;
        else if (*r.score == *best)
          r.regret = 0.0;  // both zero: no cost
      }
      if (auto it = chosen_by.find(design); it != chosen_by.end()) r.chosen_by = it->second;
      rows.push_back(std::move(r));
    }
  }
  // The variants that compare: those that score every candidate. A variant that scores only
  // some cannot say what the others cost; the worst case is over those that compare.
  std::map<std::string, bool> compares;
  for (const store::RobustnessRow& r : rows) {
    if (!compares.count(r.variant)) compares[r.variant] = true;
    if (!r.regret) compares[r.variant] = false;
  }
  std::map<Design, std::optional<double>> worst;
  for (store::RobustnessRow& r : rows) {
    r.compares = compares[r.variant];
    const Design d{r.gap_m, r.cor};
    if (!r.compares) continue;
    if (!worst[d] || *r.regret > *worst[d]) worst[d] = r.regret;
  }
  std::optional<Design> robust;
  std::optional<double> least;
  for (const auto& [d, w] : worst)
    if (w && (!least || *w < *least)) least = w, robust = d;
  for (store::RobustnessRow& r : rows) {
    const Design d{r.gap_m, r.cor};
    if (auto it = worst.find(d); it != worst.end()) r.worst_regret = it->second;
    r.robust = robust && *robust == d;
  }
  return rows;
}

}  // namespace vida::stages
