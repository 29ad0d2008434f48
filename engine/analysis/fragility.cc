#include "engine/analysis/fragility.h"

#include <LBFGSB.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "engine/common/check.h"
#include "engine/common/eigen.h"

namespace vida::analysis {

namespace {

constexpr double kLogSqrt2Pi = 0.91893853320467274178;  // ln sqrt(2 pi)

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// ln(1 - Phi(z)) and the hazard phi(z) / (1 - Phi(z)), without underflow in the far tail
// (Abramowitz & Stegun 26.2.12 for z >= 30, where erfc is below 1e-196).
double LogSurvival(double z) {
  if (z < 30) return std::log(0.5 * std::erfc(z / std::sqrt(2.0)));
  const double r = 1.0 / (z * z);
  return -0.5 * z * z - std::log(z) - kLogSqrt2Pi + std::log1p(-r + 3 * r * r);
}
double Hazard(double z) { return std::exp(-0.5 * z * z - kLogSqrt2Pi - LogSurvival(z)); }

}  // namespace

std::vector<double> MovingAverage(const std::vector<double>& y, int window) {
  VIDA_CHECK(window >= 1, "window must be >= 1");
  const int n = static_cast<int>(y.size());
  const int left = (window - 1) / 2, right = window / 2;
  std::vector<double> out(y.size());
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - left), b = std::min(n - 1, i + right);
    double s = 0;
    for (int k = a; k <= b; ++k) s += y[static_cast<size_t>(k)];
    out[static_cast<size_t>(i)] = s / (b - a + 1);
  }
  return out;
}

Capacity CapacityAt(const std::vector<double>& im, const std::vector<double>& edp,
                    double threshold) {
  VIDA_CHECK(im.size() == edp.size(), "IM and EDP differ in length");
  for (size_t i = 0; i < im.size(); ++i)
    if (edp[i] >= threshold) return {false, im[i]};
  return {true, im.empty() ? 0.0 : im.back()};
}

std::optional<FitMethod> FitMethodFromName(const std::string& name) {
  if (name == "moments") return FitMethod::kMoments;
  if (name == "mle") return FitMethod::kMle;
  return std::nullopt;
}

Expected<LognormalFit> FitMoments(const std::vector<Capacity>& caps) {
  LognormalFit f;
  double s = 0;
  std::vector<double> logs;
  for (const Capacity& c : caps) {
    if (c.censored) {
      ++f.censored;
      continue;
    }
    if (!(c.im > 0)) return Error{"fragility: capacities must be > 0"};
    logs.push_back(std::log(c.im));
    s += logs.back();
  }
  f.used = static_cast<int>(logs.size());
  if (f.used < kMinObserved)
    return Error{"fragility: fewer than " + std::to_string(kMinObserved) +
                 " records reach the threshold"};
  const double mu = s / f.used;
  double ss = 0;
  for (double l : logs) ss += (l - mu) * (l - mu);
  f.median = std::exp(mu);
  f.beta = std::sqrt(ss / (f.used - 1));
  f.biased = f.censored > 0;
  return f;
}

Expected<LognormalFit> FitMaximumLikelihood(const std::vector<Capacity>& caps) {
  auto start = FitMoments(caps);
  if (!start) return start;
  std::vector<double> x, cens;
  for (const Capacity& c : caps) {
    if (c.censored && !(c.im > 0)) return Error{"fragility: censoring IMs must be > 0"};
    (c.censored ? cens : x).push_back(std::log(c.im));
  }
  // Parameters p = (mu = ln X_m, s = ln beta). With z = (l - mu) / beta:
  //   nll = sum_obs (z^2 / 2 + s) - sum_cens ln(1 - Phi(z))   (constants dropped)
  //   d/dmu = -sum_obs z / beta - sum_cens h(z) / beta,  d/ds = sum_obs (1 - z^2) - sum_cens h z.
  auto fun = [&](const Vec& p, Vec& g) {
    const double mu = p(0), beta = std::exp(p(1));
    double v = 0, gm = 0, gs = 0;
    for (double l : x) {
      const double z = (l - mu) / beta;
      v += 0.5 * z * z + p(1);
      gm -= z / beta;
      gs += 1 - z * z;
    }
    for (double l : cens) {
      const double z = (l - mu) / beta, h = Hazard(z);
      v -= LogSurvival(z);
      gm -= h / beta;
      gs -= h * z;
    }
    g(0) = gm;
    g(1) = gs;
    return v;
  };
  const double beta_lo = 1e-4, beta_hi = 20.0;
  Vec p(2), lb(2), ub(2);
  p << std::log(start->median), std::log(std::clamp(start->beta, 1e-3, 10.0));
  lb << p(0) - 20, std::log(beta_lo);
  ub << p(0) + 20, std::log(beta_hi);
  LBFGSpp::LBFGSBParam<double> param;
  param.epsilon = 1e-8;
  param.max_iterations = 300;
  LBFGSpp::LBFGSBSolver<double> solver(param);
  Vec g(2);
  double fx = fun(p, g);
  try {
    solver.minimize(fun, p, fx, lb, ub);
  } catch (const std::exception&) {
    // A line search that cannot improve further ends at the best point found.
  }
  if (!std::isfinite(p(0)) || !std::isfinite(p(1)))
    return Error{"fragility: the likelihood fit did not converge"};
  if (p(1) > std::log(beta_hi) - 1e-6 || p(0) < lb(0) + 1e-6 || p(0) > ub(0) - 1e-6)
    return Error{
        "fragility: the likelihood has no maximum inside the bounds (too few records "
        "reach the threshold)"};
  LognormalFit f = *start;
  f.median = std::exp(p(0));
  f.beta = std::exp(p(1));
  f.biased = false;
  return f;
}

Expected<LognormalFit> Fit(const std::vector<Capacity>& caps, FitMethod method) {
  return method == FitMethod::kMle ? FitMaximumLikelihood(caps) : FitMoments(caps);
}

double FragilityAt(const LognormalFit& f, double im) {
  if (!(im > 0)) return 0.0;
  // All capacities equal (beta = 0, common on a coarse IM grid): a step at the median.
  if (!(f.beta > 0)) return im >= f.median ? 1.0 : 0.0;
  return Phi(std::log(im / f.median) / f.beta);
}

double SurfaceVolume(const std::vector<double>& im, const std::vector<double>& edp,
                     const std::vector<std::vector<double>>& v) {
  VIDA_CHECK(v.size() == edp.size(), "surface rows must match the EDP grid");
  auto trapz = [](const std::vector<double>& x, const std::vector<double>& y) {
    double s = 0;
    for (size_t i = 0; i + 1 < x.size(); ++i) s += 0.5 * (y[i] + y[i + 1]) * (x[i + 1] - x[i]);
    return s;
  };
  std::vector<double> rows;
  for (const auto& r : v) {
    VIDA_CHECK(r.size() == im.size(), "surface columns must match the IM grid");
    rows.push_back(trapz(im, r));
  }
  return trapz(edp, rows);
}

PartialVolume FittedSurfaceVolume(const std::vector<double>& im, const std::vector<double>& edp,
                                  const std::vector<std::vector<std::optional<double>>>& v) {
  VIDA_CHECK(v.size() == edp.size(), "surface rows must match the EDP grid");
  for (const auto& r : v)
    VIDA_CHECK(r.size() == im.size(), "surface columns must match the IM grid");
  double volume = 0, area = 0, total = 0;
  bool any = false;
  for (size_t j = 0; j + 1 < edp.size(); ++j)
    for (size_t i = 0; i + 1 < im.size(); ++i) {
      const double a = (im[i + 1] - im[i]) * (edp[j + 1] - edp[j]);
      total += a;
      const auto &p00 = v[j][i], &p10 = v[j][i + 1], &p01 = v[j + 1][i], &p11 = v[j + 1][i + 1];
      if (!p00 || !p10 || !p01 || !p11) continue;
      any = true;
      area += a;
      volume += a * 0.25 * (*p00 + *p10 + *p01 + *p11);
    }
  PartialVolume out;
  if (any) out.volume = volume;
  out.area = area;
  out.coverage = total > 0 ? std::clamp(area / total, 0.0, 1.0) : 0.0;
  return out;
}

double Percentile(std::vector<double> v, double p) {
  VIDA_CHECK(!v.empty(), "percentile of nothing");
  VIDA_CHECK(p >= 0 && p <= 100, "percentile outside [0, 100]");
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * p / 100;
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= v.size()) return v.back();
  return v[lo] + (h - static_cast<double>(lo)) * (v[lo + 1] - v[lo]);
}

Expected<std::vector<double>> AutomaticThresholds(const std::vector<std::vector<double>>& maxima,
                                                  int levels, double lo_pct, double hi_pct) {
  VIDA_CHECK(levels >= 2, "at least 2 threshold levels");
  std::vector<double> all;
  for (const auto& m : maxima) all.insert(all.end(), m.begin(), m.end());
  if (all.empty()) return Error{"fragility: no IDA curve to choose thresholds from"};
  // An EDP that saturates (max_abs_disp stops at the gap) gives every record the same largest
  // value: thresholds between them would tell no record from another.
  const auto [least, most] = std::minmax_element(all.begin(), all.end());
  if (*most > 0 && *most - *least < kSaturatedSpread * *most)
    return Error{"fragility: the records' largest values lie within " +
                     std::to_string(static_cast<int>(100 * kSaturatedSpread)) +
                     " % of each other (" + std::to_string(*least) + " to " +
                     std::to_string(*most) +
                     "): the EDP saturates, so no threshold tells one record from another",
                 ErrorCode::kBadInput};
  double hi = Percentile(all, hi_pct);
  for (auto m : maxima) {
    if (m.size() < static_cast<size_t>(kMinObserved)) continue;
    std::nth_element(m.begin(), m.begin() + (kMinObserved - 1), m.end(), std::greater<>());
    hi = std::min(hi, m[kMinObserved - 1]);
  }
  if (!(hi > 0))
    return Error{"fragility: fewer than " + std::to_string(kMinObserved) +
                 " records of some design ever exceed 0: no threshold inside the IDA's range"};
  double lo = Percentile(all, lo_pct);
  if (!(lo > 0 && lo < hi)) lo = hi / levels;
  std::vector<double> t;
  for (int k = 0; k + 1 < levels; ++k) t.push_back(lo + (hi - lo) * k / (levels - 1));
  t.push_back(hi);  // exactly: hi may be a record's maximum, which must still reach it
  return t;
}

std::vector<std::vector<size_t>> BootstrapSamples(size_t n, int resamples, std::uint64_t seed) {
  std::mt19937_64 rng(seed);  // its sequence is fixed by the standard; distributions are not
  std::vector<std::vector<size_t>> out(static_cast<size_t>(std::max(0, resamples)));
  for (auto& s : out) {
    s.resize(n);
    for (size_t& k : s) {
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1)
      k = std::min(n - 1, static_cast<size_t>(u * static_cast<double>(n)));
    }
  }
  return out;
}

std::optional<Interval> PercentileInterval(std::vector<double> values, int attempted,
                                           double level) {
  VIDA_CHECK(level > 0 && level < 1, "interval level outside (0, 1)");
  if (values.empty() || 2 * static_cast<long>(values.size()) < attempted) return std::nullopt;
  Interval r;
  r.lo = Percentile(values, 50 * (1 - level));
  r.hi = Percentile(values, 50 * (1 + level));
  r.resamples = static_cast<int>(values.size());
  return r;
}

FitIntervals BootstrapFit(const std::vector<Capacity>& caps, FitMethod method, int resamples,
                          std::uint64_t seed, double level) {
  std::vector<double> medians, betas;
  std::vector<Capacity> c(caps.size());
  for (const auto& s : BootstrapSamples(caps.size(), resamples, seed)) {
    for (size_t k = 0; k < s.size(); ++k) c[k] = caps[s[k]];
    if (auto f = Fit(c, method)) {
      medians.push_back(f->median);
      betas.push_back(f->beta);
    }
  }
  return {PercentileInterval(medians, resamples, level),
          PercentileInterval(betas, resamples, level)};
}

namespace {

constexpr double kBetaLo = 1e-4, kBetaHi = 20.0;

// One threshold's log capacities: observed and censored.
struct Logs {
  std::vector<double> obs, cens;
  int censored = 0;
};

// Negative log-likelihood of one threshold (constants dropped) and its derivative in mu.
double Nll(const Logs& t, double mu, double beta) {
  double v = 0;
  for (double l : t.obs) {
    const double z = (l - mu) / beta;
    v += 0.5 * z * z + std::log(beta);
  }
  for (double l : t.cens) v -= LogSurvival((l - mu) / beta);
  return v;
}
double DNllDmu(const Logs& t, double mu, double beta) {
  double g = 0;
  for (double l : t.obs) g -= (l - mu) / (beta * beta);
  for (double l : t.cens) g -= Hazard((l - mu) / beta) / beta;
  return g;
}

// The mu that minimises the summed nll of thresholds [a, b) at `beta`: the root of the summed
// derivative, which rises with mu (the log-likelihood is concave in mu), by bisection.
double BlockMu(const std::vector<Logs>& t, size_t a, size_t b, double beta) {
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (size_t j = a; j < b; ++j)
    for (const auto* v : {&t[j].obs, &t[j].cens})
      for (double l : *v) lo = std::min(lo, l), hi = std::max(hi, l);
  lo -= 40 * beta + 1;
  hi += 40 * beta + 1;
  auto d = [&](double mu) {
    double g = 0;
    for (size_t j = a; j < b; ++j) g += DNllDmu(t[j], mu, beta);
    return g;
  };
  for (int i = 0; i < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(lo)); ++i) {
    const double mid = 0.5 * (lo + hi);
    (d(mid) > 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

// Pool-adjacent-violators: the non-decreasing mu_j minimising sum_j nll_j(mu_j, beta).
std::vector<double> OrderedMus(const std::vector<Logs>& t, double beta) {
  struct Block {
    size_t a, b;
    double mu;
  };
  std::vector<Block> blocks;
  for (size_t j = 0; j < t.size(); ++j) {
    blocks.push_back({j, j + 1, BlockMu(t, j, j + 1, beta)});
    while (blocks.size() > 1 && blocks[blocks.size() - 2].mu > blocks.back().mu) {
      Block last = blocks.back();
      blocks.pop_back();
      blocks.back().b = last.b;
      blocks.back().mu = BlockMu(t, blocks.back().a, last.b, beta);
    }
  }
  std::vector<double> mu(t.size());
  for (const Block& k : blocks)
    for (size_t j = k.a; j < k.b; ++j) mu[j] = k.mu;
  return mu;
}

// The beta minimising the summed nll for given mus: the root in s = ln beta of
//   d nll / ds = sum_obs (1 - z^2) - sum_cens h(z) z,
// negative at the lower bound (z large) and positive at the upper one (z -> 0), by bisection,
// to full precision (a search on the nll's values stops at sqrt(epsilon)).
double BestBeta(const std::vector<Logs>& t, const std::vector<double>& mu) {
  auto d = [&](double s) {
    const double beta = std::exp(s);
    double g = 0;
    for (size_t j = 0; j < t.size(); ++j) {
      for (double l : t[j].obs) {
        const double z = (l - mu[j]) / beta;
        g += 1 - z * z;
      }
      for (double l : t[j].cens) {
        const double z = (l - mu[j]) / beta;
        g -= Hazard(z) * z;
      }
    }
    return g;
  };
  double a = std::log(kBetaLo), b = std::log(kBetaHi);
  if (d(a) >= 0) return kBetaLo;  // every capacity on its median: degenerate
  if (d(b) <= 0) return kBetaHi;
  for (int i = 0; i < 200 && b - a > 1e-15; ++i) {
    const double mid = 0.5 * (a + b);
    (d(mid) > 0 ? b : a) = mid;
  }
  return std::exp(0.5 * (a + b));
}

// Weighted least-squares pool-adjacent-violators of means m_j with weights w_j.
std::vector<double> OrderedMeans(const std::vector<double>& m, const std::vector<double>& w) {
  struct Block {
    size_t a, b;
    double sum, weight;
  };
  std::vector<Block> blocks;
  for (size_t j = 0; j < m.size(); ++j) {
    blocks.push_back({j, j + 1, m[j] * w[j], w[j]});
    while (blocks.size() > 1 && blocks[blocks.size() - 2].sum / blocks[blocks.size() - 2].weight >
                                    blocks.back().sum / blocks.back().weight) {
      Block last = blocks.back();
      blocks.pop_back();
      blocks.back().b = last.b;
      blocks.back().sum += last.sum;
      blocks.back().weight += last.weight;
    }
  }
  std::vector<double> out(m.size());
  for (const Block& k : blocks)
    for (size_t j = k.a; j < k.b; ++j) out[j] = k.sum / k.weight;
  return out;
}

Expected<std::vector<double>> CoherentMle(const std::vector<Logs>& t, double* beta) {
  // Start: the pooled moments' beta (one threshold's spread when the others have none).
  double ss = 0;
  long n = 0;
  for (const Logs& x : t) {
    double m = 0;
    for (double l : x.obs) m += l / x.obs.size();
    for (double l : x.obs) ss += (l - m) * (l - m);
    n += static_cast<long>(x.obs.size()) - 1;
  }
  double b = std::clamp(n > 0 ? std::sqrt(ss / n) : 0.3, 1e-3, 10.0);
  std::vector<double> mu;
  for (int it = 0; it < 500; ++it) {
    mu = OrderedMus(t, b);
    const double next = BestBeta(t, mu);
    const bool done = std::abs(next - b) <= 1e-12 * b;
    b = next;
    if (done) break;
  }
  if (b > kBetaHi * (1 - 1e-9))
    return Error{
        "fragility: the joint likelihood has no maximum inside the bounds (too few "
        "records reach the thresholds)"};
  *beta = b;
  return OrderedMus(t, b);
}

}  // namespace

Expected<std::vector<std::optional<LognormalFit>>> FitCoherent(
    const std::vector<std::vector<Capacity>>& caps, FitMethod method) {
  std::vector<std::optional<LognormalFit>> out(caps.size());
  std::vector<Logs> t;
  std::vector<size_t> fitted;  // index in caps of each entry of t
  for (size_t j = 0; j < caps.size(); ++j) {
    Logs x;
    for (const Capacity& c : caps[j]) {
      if (!(c.im > 0)) return Error{"fragility: capacities must be > 0"};
      (c.censored ? x.cens : x.obs).push_back(std::log(c.im));
      x.censored += c.censored;
    }
    if (static_cast<int>(x.obs.size()) < kMinObserved) continue;
    t.push_back(std::move(x));
    fitted.push_back(j);
  }
  if (t.empty()) return out;
  std::vector<double> mu;
  double beta = 0;
  if (method == FitMethod::kMle) {
    auto m = CoherentMle(t, &beta);
    if (!m) return Error{m.error()};
    mu = std::move(m).value();
  } else {
    std::vector<double> means, weights;
    for (const Logs& x : t) {
      double m = 0;
      for (double l : x.obs) m += l / x.obs.size();
      means.push_back(m);
      weights.push_back(static_cast<double>(x.obs.size()));
    }
    mu = OrderedMeans(means, weights);
    double ss = 0;
    long n = 0, medians = 1;
    for (size_t j = 0; j < t.size(); ++j) {
      for (double l : t[j].obs) ss += (l - mu[j]) * (l - mu[j]);
      n += static_cast<long>(t[j].obs.size());
      if (j > 0 && mu[j] != mu[j - 1]) ++medians;
    }
    beta = std::sqrt(ss / static_cast<double>(n - medians));
  }
  for (size_t k = 0; k < t.size(); ++k) {
    LognormalFit f;
    f.median = std::exp(mu[k]);
    f.beta = beta;
    f.used = static_cast<int>(t[k].obs.size());
    f.censored = t[k].censored;
    f.biased = method == FitMethod::kMoments && f.censored > 0;
    out[fitted[k]] = f;
  }
  return out;
}

CoherentIntervals BootstrapCoherent(const std::vector<std::vector<Capacity>>& caps,
                                    FitMethod method, int resamples, std::uint64_t seed,
                                    double level) {
  CoherentIntervals out;
  out.thresholds.resize(caps.size());
  if (caps.empty()) return out;
  const size_t n = caps.front().size();
  std::vector<std::vector<double>> medians(caps.size()), betas(caps.size());
  std::vector<std::vector<Capacity>> c(caps.size(), std::vector<Capacity>(n));
  for (const auto& s : BootstrapSamples(n, resamples, seed)) {
    for (size_t j = 0; j < caps.size(); ++j)
      for (size_t k = 0; k < n; ++k) c[j][k] = caps[j][s[k]];
    auto fits = FitCoherent(c, method);
    bool degenerate = !fits;
    if (fits)
      for (const auto& f : *fits)
        if (f && !(f->beta > kBetaLo * (1 + 1e-9))) degenerate = true;
    if (degenerate) {
      ++out.degenerate;
      continue;
    }
    for (size_t j = 0; j < caps.size(); ++j)
      if ((*fits)[j]) {
        medians[j].push_back((*fits)[j]->median);
        betas[j].push_back((*fits)[j]->beta);
      }
  }
  for (size_t j = 0; j < caps.size(); ++j)
    out.thresholds[j] = {PercentileInterval(medians[j], resamples, level),
                         PercentileInterval(betas[j], resamples, level)};
  return out;
}

}  // namespace vida::analysis
