// Designs of experiments over (gap, COR, Sa): the central composite design of the paper
// (Fig. 5, Table 1) and full-factorial grids.
#pragma once

#include <string>
#include <vector>

namespace vida::design {

struct Point {
  double gap = 0, cor = 0, sa = 0;  // m, -, g
  std::string kind;                 // factorial, axial, center, grid
};

struct Bounds {
  double lo = 0, hi = 0;
};

enum class CcdVariant {
  kFaceCentred,    // axial points on the faces (alpha = 1); all points inside the bounds
  kCircumscribed,  // factorial points on the bounds, axial points at +-alpha beyond them
  kInscribed,      // axial points on the bounds, factorial points at +-1/alpha inside
};

// A generated level as the decimal it stands for: `v` rounded to 12 significant digits when that
// moves it by arithmetic noise only (at most 1e-14 of it, a few units in the last place), else
// `v` unchanged. A CCD's 0.5 * (0.04 + 0.08) - 0.5 * (0.08 - 0.04) = 0.03999999999999999 gives
// 0.04, and 0.1 + 2.9 * 7 / 29 gives 0.8; a value written with 13 or more digits keeps them.
double DecimalLevel(double v);

// Rotatable alpha for k factors: (2^k)^(1/4).
double RotatableAlpha(int factors);

// 2^3 factorial + 6 axial + `center_points` centre points, in the order factorial, axial,
// centre. `alpha` <= 0 means: 1 for face-centred, rotatable otherwise.
std::vector<Point> CentralComposite(const Bounds& gap, const Bounds& cor, const Bounds& sa,
                                    CcdVariant variant, double alpha, int center_points);

// Every combination of the given values (gap slowest, Sa fastest).
std::vector<Point> Grid(const std::vector<double>& gap, const std::vector<double>& cor,
                        const std::vector<double>& sa);

// `n` points of a Latin hypercube in the box (each factor's range cut into n equal strata, one
// point in each, at a random place inside it), the one of `candidates` random hypercubes whose
// smallest distance between two points (in the unit cube) is largest: a maximin design
// (Morris & Mitchell 1995, by random search). Deterministic for a seed, on every platform (the
// generator is std::mt19937 and the uniforms are made from its raw output). Kind "lhs".
std::vector<Point> MaximinLatinHypercube(const Bounds& gap, const Bounds& cor, const Bounds& sa,
                                         int n, unsigned seed, int candidates = 200);

}  // namespace vida::design
