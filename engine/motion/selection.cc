#include "engine/motion/selection.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace vida::motion {

double FitScale(const std::vector<double>& s, const std::vector<double>& t, double lo, double hi) {
  double st = 0, ss = 0;
  for (size_t k = 0; k < t.size(); ++k) {
    st += s[k] * t[k];
    ss += s[k] * s[k];
  }
  const double f = ss > 0 ? st / ss : hi;
  return std::clamp(f, lo, hi);
}

namespace {

// The problem with the scale factors applied: the misfit of a subset.
class Problem {
 public:
  Problem(const std::vector<std::vector<double>>& s, const std::vector<double>& t,
          const SelectionOptions& o)
      : spectra_(&s),
        t_(t),
        t1_(o.plus_sigma_target.empty() ? nullptr : &o.plus_sigma_target),
        w_(o.sigma_weight) {
    scale_.assign(s.size(), 1.0);
    if (o.scale) {  // the scaled spectra (without scaling the caller's are used as they are)
      scaled_ = s;
      for (size_t i = 0; i < s.size(); ++i) {
        scale_[i] = FitScale(s[i], t, o.scale_min, o.scale_max);
        for (double& v : scaled_[i]) v *= scale_[i];
      }
      spectra_ = &scaled_;
    }
  }

  double Eval(const std::vector<int>& sub, double* mean_part = nullptr,
              double* sigma_part = nullptr) const {
    const double n = static_cast<double>(sub.size());
    double m = 0, sg = 0;
    for (size_t k = 0; k < t_.size(); ++k) {
      double sum = 0, sum2 = 0;
      for (int i : sub) {
        const double v = (*spectra_)[static_cast<size_t>(i)][k];
        sum += v;
        sum2 += v * v;
      }
      const double mean = sum / n;
      m += (mean - t_[k]) * (mean - t_[k]);
      if (t1_) {
        const double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1)) : 0.0;
        const double d = mean + std::sqrt(var) - (*t1_)[k];
        sg += d * d;
      }
    }
    if (mean_part) *mean_part = m;
    if (sigma_part) *sigma_part = sg;
    return m + w_ * sg;
  }

  const std::vector<std::vector<double>>& spectra() const { return *spectra_; }
  const std::vector<double>& target() const { return t_; }
  double scale(int i) const { return scale_[static_cast<size_t>(i)]; }

 private:
  const std::vector<std::vector<double>>* spectra_;
  std::vector<std::vector<double>> scaled_;
  const std::vector<double>& t_;
  const std::vector<double>* t1_;
  double w_;
  std::vector<double> scale_;
};

double Binomial(int n, int k) {
  double r = 1;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

// Swap local search: replace one chosen record by one left out while that lowers the misfit.
void Improve(const Problem& p, std::vector<int>& cur, double& fit, long& evaluated) {
  const int n = static_cast<int>(p.spectra().size());
  bool better = true;
  while (better) {
    better = false;
    for (size_t a = 0; a < cur.size() && !better; ++a) {
      for (int b = 0; b < n && !better; ++b) {
        if (std::find(cur.begin(), cur.end(), b) != cur.end()) continue;
        std::vector<int> trial = cur;
        trial[a] = b;
        const double f = p.Eval(trial);
        ++evaluated;
        if (f < fit - 1e-15 * (1 + fit)) {
          cur = trial;
          fit = f;
          better = true;
        }
      }
    }
  }
}

// Euclidean projection onto {0 <= w <= 1, sum w = k} (bisection on the shift).
void ProjectCappedSimplex(std::vector<double>& y, double k) {
  double lo = *std::min_element(y.begin(), y.end()) - 1.0,
         hi = *std::max_element(y.begin(), y.end());
  auto mass = [&](double tau) {
    double m = 0;
    for (double v : y) m += std::clamp(v - tau, 0.0, 1.0);
    return m;
  };
  for (int it = 0; it < 200 && hi - lo > 1e-15 * (1 + std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (mass(mid) > k ? lo : hi) = mid;
  }
  const double tau = 0.5 * (lo + hi);
  for (double& v : y) v = std::clamp(v - tau, 0.0, 1.0);
}

// A rigorous lower bound on min over subsets of the mean misfit: the relaxation to
// 0 <= w <= 1, sum w = n_s is convex, so for any feasible w, f(w) - max_s grad.(w - s) <= f*
// (Frank-Wolfe duality gap; s ranges over the relaxation's vertices, the subsets). w comes
// from accelerated projected gradient; the best bound seen is kept.
double RelaxationLowerBound(const std::vector<std::vector<double>>& s, const std::vector<double>& t,
                            int ns) {
  const size_t n = s.size(), m = t.size();
  const double inv = 1.0 / ns;
  double fro = 0;
  for (const auto& row : s)
    for (double v : row) fro += v * v;
  const double lip = 2.0 * inv * inv * fro;  // >= the largest eigenvalue of the Hessian
  if (!(lip > 0)) return 0;
  std::vector<double> w(n, static_cast<double>(ns) / n), y = w, grad(n), r(m);
  auto evaluate = [&](const std::vector<double>& x) {  // f(x), and grad at x
    std::fill(r.begin(), r.end(), 0.0);
    for (size_t i = 0; i < n; ++i)
      if (x[i] != 0)
        for (size_t k = 0; k < m; ++k) r[k] += x[i] * s[i][k];
    double f = 0;
    for (size_t k = 0; k < m; ++k) {
      r[k] = r[k] * inv - t[k];
      f += r[k] * r[k];
    }
    for (size_t i = 0; i < n; ++i) {
      double g = 0;
      for (size_t k = 0; k < m; ++k) g += s[i][k] * r[k];
      grad[i] = 2.0 * inv * g;
    }
    return f;
  };
  auto bound = [&](const std::vector<double>& x) {
    const double f = evaluate(x);
    std::vector<double> g = grad;
    double gw = 0;
    for (size_t i = 0; i < n; ++i) gw += g[i] * x[i];
    std::nth_element(g.begin(), g.begin() + (ns - 1), g.end());
    double gs = 0;
    for (int i = 0; i < ns; ++i) gs += g[static_cast<size_t>(i)];
    return f - std::max(0.0, gw - gs);
  };
  double best = bound(w), tk = 1;
  for (int it = 1; it <= 4000; ++it) {
    evaluate(y);
    std::vector<double> next = y;
    for (size_t i = 0; i < n; ++i) next[i] -= grad[i] / lip;
    ProjectCappedSimplex(next, ns);
    const double tn = 0.5 * (1 + std::sqrt(1 + 4 * tk * tk));
    for (size_t i = 0; i < n; ++i) y[i] = next[i] + (tk - 1) / tn * (next[i] - w[i]);
    w = std::move(next);
    tk = tn;
    if (it % 200 == 0) best = std::max(best, bound(w));
  }
  return std::max(0.0, best);
}

}  // namespace

double SubsetMisfit(const std::vector<std::vector<double>>& s, const std::vector<double>& t,
                    const std::vector<int>& subset) {
  return SubsetMisfit(s, t, subset, SelectionOptions{});
}

double SubsetMisfit(const std::vector<std::vector<double>>& s, const std::vector<double>& t,
                    const std::vector<int>& subset, const SelectionOptions& o) {
  return Problem(s, t, o).Eval(subset);
}

Expected<Selection> SelectRecords(const std::vector<std::vector<double>>& s,
                                  const std::vector<double>& t, const SelectionOptions& o) {
  const int n = static_cast<int>(s.size());
  if (o.count < 1 || o.count > n) return Error{"select: count must be in 1.." + std::to_string(n)};
  for (const auto& row : s)
    if (row.size() != t.size())
      return Error{"select: every spectrum needs a value at every period"};
  if (!o.plus_sigma_target.empty() && o.plus_sigma_target.size() != t.size())
    return Error{"select: the mean + sigma target needs a value at every period"};
  if (!(o.sigma_weight >= 0)) return Error{"select: sigma weight must be >= 0"};
  if (o.scale && !(o.scale_min > 0 && o.scale_max >= o.scale_min))
    return Error{"select: scale bounds need 0 < scale_min <= scale_max"};
  const Problem p(s, t, o);
  Selection out;
  out.subsets = Binomial(n, o.count);
  out.misfit = INFINITY;
  if (out.subsets <= o.exhaustive_limit) {
    // Enumerate every subset in lexicographic order.
    std::vector<int> c(o.count);
    for (int i = 0; i < o.count; ++i) c[i] = i;
    while (true) {
      const double f = p.Eval(c);
      ++out.evaluated;
      if (f < out.misfit) {
        out.misfit = f;
        out.chosen = c;
      }
      int i = o.count - 1;
      while (i >= 0 && c[i] == n - o.count + i) --i;
      if (i < 0) break;
      ++c[i];
      for (int j = i + 1; j < o.count; ++j) c[j] = c[j - 1] + 1;
    }
    out.exhaustive = true;
    out.starts_at_best = 1;
  } else {
    std::mt19937_64 rng(o.seed);
    std::vector<double> finals;
    for (int r = 0; r < std::max(1, o.restarts); ++r) {
      std::vector<int> cur;
      if (r == 0) {  // greedy: add the record that lowers the partial misfit most
        while (static_cast<int>(cur.size()) < o.count) {
          int best = -1;
          double bf = INFINITY;
          for (int b = 0; b < n; ++b) {
            if (std::find(cur.begin(), cur.end(), b) != cur.end()) continue;
            std::vector<int> trial = cur;
            trial.push_back(b);
            const double f = p.Eval(trial);
            ++out.evaluated;
            if (f < bf) {
              bf = f;
              best = b;
            }
          }
          cur.push_back(best);
        }
      } else {
        std::vector<int> all(n);
        for (int i = 0; i < n; ++i) all[i] = i;
        std::shuffle(all.begin(), all.end(), rng);
        cur.assign(all.begin(), all.begin() + o.count);
      }
      double fit = p.Eval(cur);
      Improve(p, cur, fit, out.evaluated);
      finals.push_back(fit);
      if (fit < out.misfit) {
        out.misfit = fit;
        out.chosen = cur;
      }
    }
    for (double f : finals) out.starts_at_best += f <= out.misfit * (1 + 1e-12) + 1e-300;
    std::sort(out.chosen.begin(), out.chosen.end());
  }
  p.Eval(out.chosen, &out.mean_misfit, &out.sigma_misfit);
  for (int i : out.chosen) out.scale.push_back(p.scale(i));
  out.lower_bound = out.exhaustive
                        ? out.misfit
                        : std::min(out.misfit, RelaxationLowerBound(p.spectra(), t, o.count));
  out.optimality_gap = out.misfit > 0 ? (out.misfit - out.lower_bound) / out.misfit : 0.0;
  return out;
}

}  // namespace vida::motion
