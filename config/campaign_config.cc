#include "config/campaign_config.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "config/hazard_config.h"
#include "config/job_estimate.h"
#include "config/model_config.h"
#include "config/unit_sanity.h"
#include "config/yaml_reader.h"
#include "engine/dynamics/integrator_registry.h"
#include "engine/model/structure.h"
#include "engine/motion/synthetic.h"

namespace vida::config {

namespace fs = std::filesystem;

namespace {

// Sane bounds of the physical inputs: beyond them a run is a typo, not a study, and an
// unbounded value can make a job run for ever.
constexpr double kMaxGap = 10.0;         // m
constexpr double kMaxSa = 20.0;          // g
constexpr double kMaxDuration = 3600.0;  // s, of a record or a free-decay tail
constexpr double kMaxDay = 86400.0;      // s, of heartbeats, leases and job time limits

RecordFormat ParseFormat(const MapReader& m) {
  RecordFormat f;
  auto kind = ParseFormatKind(m.String("format", "auto"));
  if (!kind) m.Fail("format", kind.error());
  f.kind = *kind;
  if (m.Has("dt")) {
    f.dt = m.Number("dt");
    if (!(*f.dt > 0 && *f.dt <= 1)) m.Fail("dt", "must be in (0, 1] s");
  }
  if (m.Has("units")) {
    f.units = m.String("units");
    if (auto u = UnitToSi(*f.units); !u) m.Fail("units", u.error());
  }
  f.header_lines = m.Integer("header_lines", f.header_lines);
  m.CheckRange("header_lines", f.header_lines, 0, 1000000, "lines");
  f.column = m.Integer("column", f.column);
  if (f.column < 0 || f.column > 1000)
    m.Fail("column", "must be in 1..1000 (1-based), or 0 for every value on a line");
  if (m.Has("time_column")) {
    f.time_column = m.Integer("time_column");
    if (*f.time_column < 1 || *f.time_column > 1000)
      m.Fail("time_column", "must be in 1..1000 (1-based)");
  }
  f.fixed_width = m.Integer("fixed_width", f.fixed_width);
  m.CheckRange("fixed_width", f.fixed_width, 0, 1000, "characters");
  f.comment = m.String("comment", f.comment);
  f.scale = m.Number("scale", f.scale);
  if (f.scale == 0 || std::abs(f.scale) > 1e6)
    m.Fail("scale", "must be non-zero and at most 1e6 in size");
  return f;
}

std::vector<double> ValuesOrRange(const MapReader& m, const std::string& key) {
  const YAML::Node n = m.Node(key);
  if (!n.IsDefined()) m.Fail(key, "is required");
  if (n.IsSequence()) return m.Numbers(key);
  if (n.IsScalar()) return {m.Number(key)};
  const MapReader r(n, m.path() + "." + key, m.file());
  const double from = r.Number("from"), to = r.Number("to");
  const int count = r.Integer("count");
  r.Finish();
  if (count < 1) r.Fail("count", "must be >= 1");
  if (count > 100000) r.Fail("count", "at most 100000 values");
  std::vector<double> v;
  for (int i = 0; i < count; ++i)
    v.push_back(count == 1 ? from : from + (to - from) * i / (count - 1));
  return v;
}

design::Bounds ParseBounds(const MapReader& f, const std::string& key) {
  const auto v = f.Numbers(key);
  if (v.size() != 2 || !(v[0] < v[1])) f.Fail(key, "must be [lower, upper] with lower < upper");
  return {v[0], v[1]};
}

// What is wrong with a design factor's value (`kind` is gap, cor or sa), or "".
std::string FactorProblem(const std::string& kind, double v) {
  if (kind == "gap" && !(v > 0)) return "gap values must be > 0 (m), got " + std::to_string(v);
  if (kind == "gap" && !(v <= kMaxGap))
    return "gap values must be at most 10 m, got " + std::to_string(v);
  if (kind == "cor" && !(v >= 0 && v <= 1))
    return "COR must be in [0, 1], got " + std::to_string(v);
  if (kind == "sa" && !(v > 0)) return "Sa must be > 0 (g), got " + std::to_string(v);
  if (kind == "sa" && !(v <= kMaxSa)) return "Sa must be at most 20 g, got " + std::to_string(v);
  return "";
}

void CheckFactor(const MapReader& m, const std::string& key, double v) {
  const std::string p = FactorProblem(key == "start" || key == "sa_levels" ? "sa" : key, v);
  if (!p.empty()) m.Fail(key, p);
}

// Where unit sanity warnings go while a file is parsed (null: nowhere, as for StagesFromText).
using Warnings = std::vector<std::string>*;

// A warning for the largest of `values` under `key` of `m` when `kind` (gap or sa) finds it
// suspicious: one line per key, however many values it has. The campaign's design and the
// Pareto levels are warned about; an IDA's Sa levels are not: they climb past 5 g on purpose
// (configs/paper.yaml goes to 7.5 g).
// Intensity levels are warned about in the measure's unit (none for PGV, in m/s).
void WarnFactor(Warnings out, const MapReader& m, const std::string& key, const std::string& kind,
                const std::vector<double>& values, motion::Measure measure) {
  if (!out || values.empty()) return;
  const double top = *std::max_element(values.begin(), values.end());
  const std::optional<std::string> w = kind == "gap" ? GapWarning(top) : SaWarning(top, measure);
  if (w)
    out->push_back(m.file() + ": " + (m.path().empty() ? "" : m.path() + ".") + key + ": " + *w);
}

// `target: {ntc: {ag, f0, tc_star, soil, topography}}`, missing values from `defaults`.
motion::NtcParameters ParseNtcTarget(const MapReader& t, motion::NtcParameters p) {
  const MapReader n = t.Map("ntc");
  p.ag_g = n.Number("ag", p.ag_g);
  p.f0 = n.Number("f0", p.f0);
  p.tc_star = n.Number("tc_star", p.tc_star);
  const std::string soil = n.String("soil", std::string(1, p.soil));
  p.soil = soil.size() == 1 ? soil[0] : '?';
  p.topography = n.Integer("topography", p.topography);
  n.Finish();
  t.Finish();
  if (auto ts = motion::TargetSpectrum::Ntc(p); !ts) n.Fail("", ts.error());
  return p;
}

// `s` in lower case (ASCII).
std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// What a record path is relative to, for the error of a file or folder not found there.
std::string RootHint(const fs::path& root, const CampaignOverrides& ov) {
  return ov.records_root ? " (record paths are relative to --records " + root.string() + ")"
                         : " (record paths are relative to " + root.string() +
                               ", the config's folder and its records.root; give --records DIR "
                               "to read them from another folder)";
}

void ParseRecords(const MapReader& r, const fs::path& base, const CampaignOverrides& ov,
                  RecordsSpec& out, Warnings warnings) {
  if (r.Has("synthetic")) {
    const MapReader s = r.Map("synthetic");
    SyntheticRecords syn;
    syn.count = s.Integer("count", syn.count);
    if (syn.count < 1) s.Fail("count", "must be >= 1");
    if (syn.count > 10000) s.Fail("count", "at most 10000 synthetic records");
    const double seed = s.Number("seed", static_cast<double>(syn.seed));
    if (seed < 0 || seed > 9007199254740992.0 || seed != std::floor(seed))
      s.Fail("seed", "must be an integer in 0..2^53");
    syn.seed = static_cast<std::uint64_t>(seed);
    syn.duration = s.Number("duration", syn.duration);
    if (!(syn.duration > 0 && syn.duration <= kMaxDuration))
      s.Fail("duration", "must be in (0, 3600] s");
    syn.dt = s.Number("dt", syn.dt);
    if (!(syn.dt > 0 && syn.dt <= 1)) s.Fail("dt", "must be in (0, 1] s");
    if (syn.duration / syn.dt > 16777216.0) s.Fail("duration", "more than 2^24 samples at this dt");
    if (s.Has("target")) syn.target = ParseNtcTarget(s.Map("target"), syn.target);
    s.Finish();
    out.synthetic = syn;
  }
  // The spectrum real records were selected for (shown against theirs in the report).
  if (r.Has("target")) out.target = ParseNtcTarget(r.Map("target"), SyntheticRecords{}.target);
  fs::path root = base;
  if (r.Has("root")) root = base / r.String("root");
  if (ov.records_root) root = *ov.records_root;
  // The options every file shares: directly under records (`records: {format: peer, units: g}`),
  // or, as before, in a map under records.format (`records: {format: {format: peer, units: g}}`).
  RecordFormat shared;
  if (r.Has("format") && r.Node("format").IsMap()) {
    for (const char* k : {"units", "dt", "header_lines", "column", "time_column", "fixed_width",
                          "comment", "scale"})
      if (r.Has(k))
        r.Fail(k,
               "give the record options either directly under records or in the map under "
               "records.format, not both");
    const MapReader f = r.Map("format");
    shared = ParseFormat(f);
    f.Finish();
  } else {
    shared = ParseFormat(r);
  }
  if (r.Has("folder")) {
    const fs::path folder = root / r.String("folder");
    const std::string pattern = r.String("pattern", "*");
    std::error_code ec;
    if (!fs::is_directory(folder, ec))
      r.Fail("folder", folder.string() + ": no such folder" +
                           (ec ? " (" + ec.message() + ")" : "") + RootHint(root, ov));
    std::vector<std::string> found;
    // "*.AT2" matches ARL360.at2 too: file systems and record archives mix the cases.
    const std::string ext = Lower(pattern.rfind("*", 0) == 0 ? pattern.substr(1) : pattern);
    const fs::directory_iterator listing(folder, ec);
    if (ec) r.Fail("folder", folder.string() + ": cannot be listed: " + ec.message());
    for (const auto& e : listing) {
      if (!e.is_regular_file(ec)) continue;
      const std::string name = Lower(e.path().filename().string());
      if (ext.empty() || (name.size() >= ext.size() &&
                          name.compare(name.size() - ext.size(), ext.size(), ext) == 0))
        found.push_back(e.path().string());
    }
    std::sort(found.begin(), found.end());
    if (found.empty())
      r.Fail("folder", folder.string() + ": no record files match '" + pattern + "'");
    for (const auto& f : found) out.files.push_back({f, shared});
  } else {
    r.Node("pattern");
  }
  if (r.Has("files")) {
    const YAML::Node files = r.Node("files");
    if (!files.IsSequence())
      r.Fail("files", "must be a list of paths or {path: ..., format options}");
    for (size_t i = 0; i < files.size(); ++i) {
      const std::string key = r.path() + ".files[" + std::to_string(i) + "]";
      if (files[i].IsScalar()) {
        out.files.push_back({(root / files[i].Scalar()).string(), shared});
      } else {
        const MapReader f(files[i], key, r.file());
        RecordFormat fmt = shared;
        const RecordFormat own = ParseFormat(f);
        // Options given on the entry override the shared ones.
        for (const char* k : {"format", "dt", "units", "header_lines", "column", "time_column",
                              "fixed_width", "comment", "scale"}) {
          if (!f.Has(k)) continue;
          const std::string s = k;
          if (s == "format") fmt.kind = own.kind;
          if (s == "dt") fmt.dt = own.dt;
          if (s == "units") fmt.units = own.units;
          if (s == "header_lines") fmt.header_lines = own.header_lines;
          if (s == "column") fmt.column = own.column;
          if (s == "time_column") fmt.time_column = own.time_column;
          if (s == "fixed_width") fmt.fixed_width = own.fixed_width;
          if (s == "comment") fmt.comment = own.comment;
          if (s == "scale") fmt.scale = own.scale;
        }
        out.files.push_back({(root / f.String("path")).string(), fmt});
        f.Finish();
      }
    }
  }
  r.Finish();
  if (out.files.empty() && !out.synthetic)
    r.Fail("", "give files, a folder, or synthetic generation settings");
  // Every file must exist and parse before anything runs.
  for (size_t i = 0; i < out.files.size(); ++i) {
    auto rec = ReadRecord(out.files[i].path, out.files[i].format);
    if (!rec) {
      std::error_code ec;
      throw ConfigError(r.file() + ": " + r.path() + ": " + rec.error() +
                        (fs::exists(out.files[i].path, ec) ? "" : RootHint(root, ov)));
    }
    out.names.push_back(rec->name);
    if (auto w = PgaWarning(motion::PgaG(*rec), out.files[i].format.units); w && warnings)
      warnings->push_back(out.files[i].path + " (" + r.path() + "): " + *w);
  }
  // The generator's names ("synthetic-<seed>"), as scheduler::Prepare will store them.
  for (int i = 0; out.synthetic && i < out.synthetic->count; ++i)
    out.names.push_back(motion::SyntheticName(out.synthetic->seed + static_cast<std::uint64_t>(i)));
}

void ParseDesign(const MapReader& d, DesignSpec& out, Warnings warnings, motion::Measure measure) {
  const std::string type = d.String("type", "ccd");
  if (type == "ccd") {
    out.kind = DesignSpec::Kind::kCcd;
    if (d.Has("variant")) {  // else DesignSpec's own
      const std::string variant = d.String("variant");
      if (variant == "face_centered" || variant == "face_centred" || variant == "ccf") {
        out.variant = design::CcdVariant::kFaceCentred;
      } else if (variant == "circumscribed" || variant == "ccc") {
        out.variant = design::CcdVariant::kCircumscribed;
      } else if (variant == "inscribed" || variant == "cci") {
        out.variant = design::CcdVariant::kInscribed;
      } else {
        d.Fail("variant", "must be face_centered, circumscribed or inscribed");
      }
    }
    out.alpha = d.Number("alpha", out.alpha);
    if (out.alpha < 0 || out.alpha > 10)
      d.Fail("alpha", "must be in [0, 10] (0: the variant's own)");
    out.center_points = d.Integer("center_points", out.center_points);
    if (out.center_points < 0 || out.center_points > 1000)
      d.Fail("center_points", "must be >= 0 and at most 1000");
    const MapReader f = d.Map("factors");
    out.gap = ParseBounds(f, "gap");
    out.cor = ParseBounds(f, "cor");
    out.sa = ParseBounds(f, "sa");
    f.Finish();
    std::vector<double> gaps, sas;
    for (const design::Point& p : design::CentralComposite(out.gap, out.cor, out.sa, out.variant,
                                                           out.alpha, out.center_points)) {
      CheckFactor(f, "gap", p.gap);
      CheckFactor(f, "cor", p.cor);
      CheckFactor(f, "sa", p.sa);
      gaps.push_back(p.gap);
      sas.push_back(p.sa);
    }
    WarnFactor(warnings, f, "gap", "gap", gaps, measure);
    WarnFactor(warnings, f, "sa", "sa", sas, measure);
  } else if (type == "grid") {
    out.kind = DesignSpec::Kind::kGrid;
    const MapReader f = d.Map("factors");
    out.gap_values = ValuesOrRange(f, "gap");
    out.cor_values = ValuesOrRange(f, "cor");
    out.sa_values = ValuesOrRange(f, "sa");
    f.Finish();
    if (static_cast<double>(out.gap_values.size()) * out.cor_values.size() * out.sa_values.size() >
        1e7)
      d.Fail("factors", "more than 10^7 grid points");
    for (double v : out.gap_values) CheckFactor(f, "gap", v);
    for (double v : out.cor_values) CheckFactor(f, "cor", v);
    for (double v : out.sa_values) CheckFactor(f, "sa", v);
    WarnFactor(warnings, f, "gap", "gap", out.gap_values, measure);
    WarnFactor(warnings, f, "sa", "sa", out.sa_values, measure);
  } else if (type == "benchmark") {
    out.kind = DesignSpec::Kind::kBenchmark;
    out.benchmark_jobs = d.Integer("jobs");
    if (out.benchmark_jobs < 1 || out.benchmark_jobs > kMaxJobs)
      d.Fail("jobs", "must be in 1.." + std::to_string(kMaxJobs) +
                         " (the most jobs one campaign may make)");
    out.benchmark_work_s = d.Number("work_s", out.benchmark_work_s);
    d.CheckRange("work_s", out.benchmark_work_s, 0, kMaxDay, "s");
  } else if (type == "bifurcation") {
    out.kind = DesignSpec::Kind::kBifurcation;
    BifurcationSpec& b = out.bifurcation;
    b.gap = d.Number("gap");
    if (!(b.gap > 0)) d.Fail("gap", "must be > 0 (m)");
    if (!(b.gap <= kMaxGap)) d.Fail("gap", "must be at most 10 m");
    WarnFactor(warnings, d, "gap", "gap", {b.gap}, measure);
    b.cor = d.Number("cor");
    if (!(b.cor >= 0 && b.cor <= 1)) d.Fail("cor", "must be in [0, 1]");
    const std::string sweep = d.String("sweep", b.sweep_frequency ? "frequency" : "amplitude");
    if (sweep != "frequency" && sweep != "amplitude")
      d.Fail("sweep", "must be frequency or amplitude");
    b.sweep_frequency = sweep == "frequency";
    const std::string swept = b.sweep_frequency ? "frequency" : "amplitude";
    const std::string fixed = b.sweep_frequency ? "amplitude" : "frequency";
    const std::vector<double> range = d.Numbers(swept);
    if (range.size() != 2) d.Fail(swept, "must be [from, to] when it is swept");
    b.from = range[0];
    b.to = range[1];
    const double f = d.Number(fixed);
    if (b.sweep_frequency)
      b.amplitude = f;
    else
      b.frequency = f;
    b.points = d.Integer("points", b.points);
    if (b.points < 1 || b.points > 1000000) d.Fail("points", "must be in 1..1000000");
    b.samples_per_period = d.Integer("samples_per_period", b.samples_per_period);
    if (b.samples_per_period < 8 || b.samples_per_period > 65536)
      d.Fail("samples_per_period", "must be in 8..65536");
    b.periods.transient_periods = d.Integer("transient_periods", b.periods.transient_periods);
    if (b.periods.transient_periods < 0 || b.periods.transient_periods > 1000000)
      d.Fail("transient_periods", "must be in 0..1000000");
    b.periods.kept_periods = d.Integer("kept_periods", b.periods.kept_periods);
    if (b.periods.kept_periods < 1 || b.periods.kept_periods > 100000)
      d.Fail("kept_periods", "must be in 1..100000");
    for (int i = 0; i < b.points; ++i) {
      if (auto v = chaos::Validate(b.Point(i)); !v) {
        const std::string key = v.error().substr(0, v.error().find(':'));
        d.Fail(key == swept || key == fixed ? key : swept,
               v.error().substr(v.error().find(':') + 2));
      }
    }
  } else {
    d.Fail("type", "must be ccd, grid, bifurcation or benchmark");
  }
  d.Finish();
}

}  // namespace

chaos::Harmonic BifurcationSpec::Point(int i) const {
  const double x = points > 1 ? from + (to - from) * i / (points - 1) : from;
  chaos::Harmonic h;
  h.amplitude = sweep_frequency ? amplitude : x;
  h.frequency = sweep_frequency ? x : frequency;
  h.samples_per_period = samples_per_period;
  return h;
}

namespace {

// `name`, or the names of `records` it could have meant: "no record 'x' in the campaign (it has
// ...)".
std::string UnknownRecord(const std::string& name, const std::vector<std::string>& records) {
  std::string best;
  size_t best_d = 3;
  for (const std::string& r : records) {
    const size_t d = EditDistance(name, r);
    if (d < best_d) best = r, best_d = d;
  }
  std::string m = "no record named '" + name + "' in the campaign";
  if (!best.empty()) return m + ", did you mean '" + best + "'?";
  m += " (it has ";
  for (size_t i = 0; i < records.size() && i < 5; ++i) m += (i ? ", " : "") + records[i];
  return m + (records.size() > 5 ? ", ...)" : ")");
}

// stages.surrogate.refine.
void ParseRefine(const MapReader& r, StagesSpec& s) {
  s.refine = true;
  s.refine_budget = r.Integer("budget", s.refine_budget);
  if (s.refine_budget < 1 || s.refine_budget > 100000) r.Fail("budget", "must be in 1..100000");
  s.refine_batch = r.Integer("batch", s.refine_batch);
  if (s.refine_batch < 1 || s.refine_batch > s.refine_budget)
    r.Fail("batch", "must be in 1..budget");
  s.refine_target_q2 = r.Number("target_q2", s.refine_target_q2);
  if (!(s.refine_target_q2 > 0 && s.refine_target_q2 <= 1))
    r.Fail("target_q2", "must be in (0, 1]");
  r.Finish();
}

// stages.surrogate.
void ParseSurrogate(const MapReader& m, StagesSpec& s) {
  s.surrogate = true;
  s.trend = m.String("trend", s.trend);
  if (s.trend != "constant" && s.trend != "linear" && s.trend != "quadratic")
    m.Fail("trend", "must be constant, linear or quadratic");
  s.kernel = m.String("kernel", s.kernel);
  if (s.kernel != "gaussian" && s.kernel != "exponential" && s.kernel != "matern32" &&
      s.kernel != "matern52")
    m.Fail("kernel", "must be gaussian, exponential, matern32 or matern52");
  s.nugget = m.Bool("nugget", s.nugget);
  s.starts = m.Integer("starts", s.starts);
  if (s.starts < 1 || s.starts > 1000) m.Fail("starts", "must be >= 1 and at most 1000");
  s.transform = m.String("transform", s.transform);
  if (s.transform != "none" && s.transform != "log1p" && s.transform != "log")
    m.Fail("transform", "must be none, log1p or log (the counts' modelling space)");
  s.o1_transform = m.String("o1_transform", s.o1_transform);
  if (s.o1_transform != "none" && s.o1_transform != "logit")
    m.Fail("o1_transform", "must be none or logit");
  s.stochastic = m.Bool("stochastic", s.stochastic);
  s.o2 = m.String("o2", s.o2);
  if (std::find_if(std::begin(kCountMeasures), std::end(kCountMeasures),
                   [&](const char* c) { return s.o2 == c; }) == std::end(kCountMeasures))
    m.Fail("o2", "must be n_imp, n_imp_all, n_episodes or n_contact_steps (the count O2 models)");
  if (m.Has("refine")) ParseRefine(m.Map("refine"), s);
  m.Finish();
}

// stages.validation (after the surrogate, which it needs).
void ParseValidation(const MapReader& st, StagesSpec& s) {
  const MapReader m = st.Map("validation");
  s.validation = true;
  s.validation_points = m.Integer("points", s.validation_points);
  if (s.validation_points < 3 || s.validation_points > 10000)
    m.Fail("points", "must be in 3..10000");
  const int seed = m.Integer("seed", static_cast<int>(s.validation_seed));
  if (seed < 0) m.Fail("seed", "must be >= 0");
  s.validation_seed = static_cast<unsigned>(seed);
  m.Finish();
  if (!s.surrogate) st.Fail("validation", "needs the surrogate stage");
}

// stages.pareto.
void ParsePareto(const MapReader& st, StagesSpec& s, Warnings warnings, motion::Measure measure) {
  const MapReader m = st.Map("pareto");
  s.pareto = true;
  s.grid = m.Integer("grid", s.grid);
  if (s.grid < 2 || s.grid > 201) m.Fail("grid", "must be in 2..201");
  if (m.Has("sa_levels")) s.sa_levels = m.Numbers("sa_levels");
  for (double v : s.sa_levels) CheckFactor(m, "sa_levels", v);
  WarnFactor(warnings, m, "sa_levels", "sa", s.sa_levels, measure);
  const std::string source = m.String("source", "surrogate");
  if (source == "surrogate") {
    s.front_source = StagesSpec::FrontSource::kSurrogate;
  } else if (source == "simulations") {
    s.front_source = StagesSpec::FrontSource::kSimulations;
  } else if (source == "both") {
    s.front_source = StagesSpec::FrontSource::kBoth;
  } else {
    m.Fail("source", "must be surrogate, simulations or both");
  }
  if (m.Has("direct_grid")) {
    const std::vector<double> g = m.Numbers("direct_grid");
    if (g.size() != 3) m.Fail("direct_grid", "give three point counts: along gap, COR and Sa");
    s.direct_grid.clear();
    for (double v : g) {
      if (v != static_cast<int>(v) || v < 1 || v > 101)
        m.Fail("direct_grid", "point counts are integers in 1..101");
      s.direct_grid.push_back(static_cast<int>(v));
    }
  }
  m.Finish();
  if (!s.surrogate && s.front_source != StagesSpec::FrontSource::kSimulations)
    st.Fail("pareto", "needs the surrogate stage (or source: simulations)");
}

// stages.ida.designs or stages.ida.also (`key`): [gap, COR] pairs.
void ParseIdaDesigns(const MapReader& m, const std::string& key,
                     std::vector<std::pair<double, double>>& designs, Warnings warnings,
                     motion::Measure measure) {
  const auto rows = m.NumberRows(key, 2, "[gap, COR]");
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string at = key + "[" + std::to_string(i) + "]";
    if (auto p = FactorProblem("gap", rows[i][0]); !p.empty()) m.FailAt(at + "[0]", p);
    if (auto p = FactorProblem("cor", rows[i][1]); !p.empty()) m.FailAt(at + "[1]", p);
    designs.emplace_back(rows[i][0], rows[i][1]);
  }
  std::vector<double> gaps;
  for (const auto& d : designs) gaps.push_back(d.first);
  WarnFactor(warnings, m, key, "gap", gaps, measure);
}

// stages.ida.records, checked against the campaign's record names `records` (null: unchecked).
void ParseIdaRecords(const MapReader& m, const std::vector<std::string>* records, StagesSpec& s) {
  s.ida_records = m.Strings("records");
  for (size_t i = 0; i < s.ida_records.size(); ++i)
    if (std::find(s.ida_records.begin(), s.ida_records.begin() + i, s.ida_records[i]) !=
        s.ida_records.begin() + i)
      m.FailAt("records[" + std::to_string(i) + "]", "'" + s.ida_records[i] + "' is listed twice");
  for (size_t i = 0; records && i < s.ida_records.size(); ++i) {
    if (std::find(records->begin(), records->end(), s.ida_records[i]) == records->end())
      m.FailAt("records[" + std::to_string(i) + "]", UnknownRecord(s.ida_records[i], *records));
  }
}

// stages.ida.hunt_fill.
void ParseHuntFill(const MapReader& h, StagesSpec& s) {
  s.hunt_fill = true;
  s.hunt.budget = h.Integer("budget", s.hunt.budget);
  if (s.hunt.budget < 2 || s.hunt.budget > 1000)
    h.Fail("budget", "must be >= 2 runs per record and at most 1000");
  s.hunt.start = h.Number("start", s.hunt.start);
  CheckFactor(h, "start", s.hunt.start);
  s.hunt.step = h.Number("step", s.hunt.step);
  if (!(s.hunt.step > 0 && s.hunt.step <= kMaxSa)) h.Fail("step", "must be in (0, 20] g");
  s.hunt.growth = h.Number("growth", s.hunt.growth);
  h.CheckRange("growth", s.hunt.growth, 0, kMaxSa, "g");
  s.hunt.target = h.Number("target");
  if (!(s.hunt.target > 0)) h.Fail("target", "must be > 0 (the EDP that ends the hunt)");
  s.hunt.resolution = h.Number("resolution", s.hunt.resolution);
  if (!(s.hunt.resolution > 0 && s.hunt.resolution <= 1))
    h.Fail("resolution", "must be in (0, 1] g");
  h.Finish();
}

// stages.ida (after pareto, which it may pick designs from).
void ParseIda(const MapReader& st, const std::vector<std::string>* records, StagesSpec& s,
              Warnings warnings, motion::Measure measure) {
  const MapReader m = st.Map("ida");
  s.ida = true;
  s.pick = m.Integer("pick", s.pick);
  if (s.pick < 1 || s.pick > 1000) m.Fail("pick", "must be >= 1 and at most 1000");
  if (m.Has("designs")) ParseIdaDesigns(m, "designs", s.designs, warnings, measure);
  if (m.Has("also")) ParseIdaDesigns(m, "also", s.also_designs, warnings, measure);
  if (m.Has("records")) ParseIdaRecords(m, records, s);
  if (m.Has("sa") == m.Has("hunt_fill"))
    m.Fail("", "give sa: (a fixed grid) or hunt_fill: (adaptive), one of them");
  if (m.Has("sa")) {
    s.ida_sa = ValuesOrRange(m, "sa");
    for (double v : s.ida_sa) CheckFactor(m, "sa", v);
  } else {
    ParseHuntFill(m.Map("hunt_fill"), s);
  }
  m.Finish();
  if (s.designs.empty() && !s.pareto)
    st.Fail("ida", "needs designs: or the pareto stage to pick from");
}

// stages.fragility (after the IDA, which it needs).
void ParseFragility(const MapReader& st, StagesSpec& s) {
  const MapReader m = st.Map("fragility");
  s.fragility = true;
  s.edp = m.String("edp", s.edp);
  std::string known;
  bool found = false;
  for (const char* e : kFragilityEdps) {
    found = found || s.edp == e;
    known += (known.empty() ? "" : ", ") + std::string(e);
  }
  if (!found) m.Fail("edp", "must be one of " + known);
  s.window = m.Integer("window", s.window);
  if (s.window < 1 || s.window > 1000) m.Fail("window", "must be >= 1 and at most 1000");
  if (m.Has("thresholds") && m.Has("levels"))
    m.Fail("levels",
           "counts the thresholds chosen from the IDA: give thresholds: or levels:, "
           "not both");
  if (m.Has("thresholds")) {
    s.thresholds = ValuesOrRange(m, "thresholds");
    if (s.thresholds.size() < 2) m.Fail("thresholds", "give at least 2 thresholds");
    for (size_t i = 1; i < s.thresholds.size(); ++i)
      if (!(s.thresholds[i] > s.thresholds[i - 1])) m.Fail("thresholds", "must be increasing");
  }
  s.threshold_levels = m.Integer("levels", s.threshold_levels);
  if (s.threshold_levels < 2 || s.threshold_levels > 1000)
    m.Fail("levels", "must be >= 2 and at most 1000");
  s.method = m.String("method", s.method);
  if (s.method != "moments" && s.method != "mle") m.Fail("method", "must be mle or moments");
  s.bootstrap = m.Integer("bootstrap", s.bootstrap);
  if (s.bootstrap < 0 || s.bootstrap > 100000)
    m.Fail("bootstrap", "must be >= 0 resamples (0: no interval) and at most 100000");
  s.bootstrap_seed = m.Integer("seed", s.bootstrap_seed);
  if (s.bootstrap_seed < 0) m.Fail("seed", "must be >= 0");
  s.choose_by = m.String("choose_by", s.choose_by);
  if (!s.choose_by.empty() && s.choose_by != "risk" && s.choose_by != "volume")
    m.Fail("choose_by", "must be risk or volume");
  s.min_coverage = m.Number("min_coverage", s.min_coverage);
  m.CheckRange("min_coverage", s.min_coverage, 0, 1, "");
  if (m.Has("sa_range")) {
    const std::vector<double> r = m.Numbers("sa_range");
    if (r.size() != 2 || !(r[0] > 0) || !(r[1] > r[0]) || !std::isfinite(r[1]))
      m.Fail("sa_range", "give [lo, hi] with 0 < lo < hi: the intensities the volume spans");
    s.sa_range = std::pair{r[0], r[1]};
  }
  m.Finish();
  if (!s.ida) st.Fail("fragility", "needs the ida stage");
}

// `records`: the campaign's record names, to check stages.ida.records against (null: unchecked).
StagesSpec ParseStages(const MapReader& st, const std::vector<std::string>* records,
                       Warnings warnings, motion::Measure measure = motion::Measure::kSaT1) {
  StagesSpec s;
  if (st.Has("surrogate")) ParseSurrogate(st.Map("surrogate"), s);
  if (st.Has("validation")) ParseValidation(st, s);
  if (st.Has("pareto")) ParsePareto(st, s, warnings, measure);
  if (st.Has("ida")) ParseIda(st, records, s, warnings, measure);
  if (st.Has("fragility")) ParseFragility(st, s);
  if (st.Has("checks")) {
    const MapReader c = st.Map("checks");
    s.yield_stress_pa = c.Number("yield_stress", s.yield_stress_pa);
    if (!(s.yield_stress_pa > 0 && s.yield_stress_pa < 1e10))
      c.Fail("yield_stress", "must be in (0, 1e10) Pa (235e6 for S235 steel)");
    s.max_scale = c.Number("max_scale", s.max_scale);
    if (!(s.max_scale >= 1 && s.max_scale <= 1e6)) c.Fail("max_scale", "must be in [1, 1e6]");
    c.Finish();
  }
  st.Finish();
  return s;
}

}  // namespace

Expected<StagesSpec> StagesFromText(const std::string& text, const std::string& where) {
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap() || !root["stages"]) return StagesSpec{};
    const MapReader top(root, "", where);
    return ParseStages(top.Map("stages"), nullptr, nullptr);
  } catch (const ConfigError& e) {
    return Error{e.what()};
  } catch (const YAML::Exception& e) {
    return Error{where + ": invalid YAML: " + e.what()};
  }
}

Expected<std::optional<motion::NtcParameters>> TargetFromText(const std::string& text,
                                                              const std::string& where) {
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap() || !root["records"] || !root["records"].IsMap())
      return std::optional<motion::NtcParameters>();
    const MapReader top(root, "", where);
    const MapReader r = top.Map("records");
    if (r.Has("target"))
      return std::optional(ParseNtcTarget(r.Map("target"), SyntheticRecords{}.target));
    if (!r.Has("synthetic")) return std::optional<motion::NtcParameters>();
    const MapReader s = r.Map("synthetic");
    SyntheticRecords syn;
    return std::optional(s.Has("target") ? ParseNtcTarget(s.Map("target"), syn.target)
                                         : syn.target);
  } catch (const ConfigError& e) {
    return Error{e.what()};
  } catch (const YAML::Exception& e) {
    return Error{where + ": invalid YAML: " + e.what()};
  }
}

namespace {

// Whether two YAML nodes hold the same content (scalars by their text; maps by key, in any
// order; sequences in order).
bool SameYaml(const YAML::Node& a, const YAML::Node& b) {
  if (a.Type() != b.Type()) return false;
  if (a.IsScalar()) return a.Scalar() == b.Scalar();
  if (a.IsSequence()) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (!SameYaml(a[i], b[i])) return false;
    return true;
  }
  if (a.IsMap()) {
    if (a.size() != b.size()) return false;
    for (const auto& kv : a) {
      if (!kv.first.IsScalar()) return false;
      const YAML::Node other = b[kv.first.Scalar()];
      if (!other.IsDefined() || !SameYaml(kv.second, other)) return false;
    }
    return true;
  }
  return true;  // both null or both undefined
}

// intensity: {measure, period, periods: {from, to, count}, damping} (docs/intensity.md).
void ParseIntensity(const MapReader& i, IntensitySpec& out) {
  const std::string measure = i.String("measure", motion::MeasureName(out.measure));
  if (!motion::MeasureFromName(measure, &out.measure))
    i.Fail("measure", "must be sa_t1, sa, sa_avg, pga or pgv, got '" + measure + "'");
  const bool sa = out.measure == motion::Measure::kSaT1 || out.measure == motion::Measure::kSa;
  if (i.Has("period")) {
    if (!sa)
      i.Fail("period",
             std::string("is not used by measure ") + measure +
                 (out.measure == motion::Measure::kSaAvg ? " (it takes periods: {from, to, count})"
                                                         : " (it has no period)"));
    out.period = i.Number("period");
    if (!(*out.period > 0 && *out.period <= 10)) i.Fail("period", "must be in (0, 10] s");
  } else if (out.measure == motion::Measure::kSa) {
    i.Fail("period", "is required when measure is sa");
  }
  if (i.Has("periods")) {
    if (out.measure != motion::Measure::kSaAvg)
      i.Fail("periods", "is used by measure sa_avg only, not " + measure);
    const MapReader p = i.Map("periods");
    if (p.Has("from")) {
      out.from = p.Number("from");
      if (!(*out.from > 0 && *out.from <= 10)) p.Fail("from", "must be in (0, 10] s");
    }
    if (p.Has("to")) {
      out.to = p.Number("to");
      if (!(*out.to > 0 && *out.to <= 10)) p.Fail("to", "must be in (0, 10] s");
    }
    if (out.from && out.to && !(*out.to > *out.from))
      p.Fail("to", "must be greater than from (" + std::to_string(*out.from) + " s)");
    out.count = p.Integer("count", out.count);
    if (out.count < 2 || out.count > 100) p.Fail("count", "must be in 2..100");
    p.Finish();
  }
  const double damping = i.Number("damping", 0.05);
  if (damping != 0.05) i.Fail("damping", "only 5 % damping (0.05) is supported");
  i.Finish();
}

// Refuses a campaign of more than kMaxJobs jobs (docs/guide.md, section 4), naming the key of
// the stage that makes the most.
void CheckJobBound(const MapReader& top, const CampaignSpec& c) {
  const JobEstimate e = EstimateJobs(c);
  if (e.total() <= kMaxJobs) return;
  const std::string records = " x " + std::to_string(e.records) + " record(s)";
  const std::string over = "; " + std::string(e.bound() ? "at most " : "") +
                           std::to_string(e.total()) + " jobs in all (" + DescribeJobs(e) +
                           "), above the " + std::to_string(kMaxJobs) +
                           " one campaign may make (the scale vida is measured at, "
                           "docs/performance.md): ";
  const long most = std::max({e.campaign, e.validation, e.direct, e.refinement, e.ida});
  const StagesSpec& s = c.stages;
  if (most == e.direct)
    top.Map("stages").Map("pareto").Fail(
        "direct_grid", std::to_string(s.direct_grid[0]) + " x " + std::to_string(s.direct_grid[1]) +
                           " x " + std::to_string(s.direct_grid[2]) + " designs" + records +
                           " make " + std::to_string(e.direct) + " simulated-front jobs" + over +
                           "give fewer points along gap, COR and Sa");
  if (most == e.validation)
    top.Map("stages")
        .Map("validation")
        .Fail("points", std::to_string(s.validation_points) + " designs" + records + " make " +
                            std::to_string(e.validation) + " validation jobs" + over +
                            "give fewer points");
  if (most == e.refinement)
    top.Map("stages")
        .Map("surrogate")
        .Map("refine")
        .Fail("budget", std::to_string(s.refine_budget) + " designs" + records + " make up to " +
                            std::to_string(e.refinement) + " refinement jobs" + over +
                            "give a smaller budget");
  if (most == e.ida) {
    const MapReader ida = top.Map("stages").Map("ida");
    const std::string what =
        std::to_string(e.ida_designs) + " design(s) x " + std::to_string(e.ida_records) +
        " record(s) x " + std::to_string(e.ida_levels) + " level(s) make " +
        (e.ida_bound ? "up to " : "") + std::to_string(e.ida) + " IDA jobs" + over;
    if (s.hunt_fill) ida.Map("hunt_fill").Fail("budget", what + "give a smaller budget");
    ida.Fail("sa", what + "give fewer levels");
  }
  if (c.design.kind == DesignSpec::Kind::kBenchmark)
    top.Map("design").Fail("jobs",
                           std::to_string(e.campaign) + " benchmark jobs" + over + "give fewer");
  const std::string what = std::to_string(e.points) + " design points" + records + " make " +
                           std::to_string(e.campaign) + " jobs" + over;
  if (c.design.kind == DesignSpec::Kind::kGrid)
    top.Map("design").Fail("factors", what + "give fewer values");
  top.Fail("records", what + "give fewer records");
}

}  // namespace

std::vector<std::string> ChangedSections(const std::string& before, const std::string& after) {
  YAML::Node loaded_a, loaded_b;
  try {
    loaded_a = YAML::Load(before);
    loaded_b = YAML::Load(after);
  } catch (const YAML::Exception&) {
    return {"(not YAML)"};
  }
  const YAML::Node& a = loaded_a;  // const: a look-up must never add a key
  const YAML::Node& b = loaded_b;
  if (!a.IsMap() || !b.IsMap())
    return SameYaml(a, b) ? std::vector<std::string>{} : std::vector<std::string>{"(not a map)"};
  std::vector<std::string> out;
  for (const auto& kv : b) {
    const std::string key = kv.first.Scalar();
    const YAML::Node old = a[key];
    if (!old.IsDefined() || !SameYaml(old, kv.second)) out.push_back(key);
  }
  for (const auto& kv : a)
    if (!b[kv.first.Scalar()].IsDefined()) out.push_back(kv.first.Scalar());
  return out;
}

dynamics::SimulationOptions SimulationOptionsFor(const IntegratorSpec& s, double gap, double cor) {
  dynamics::SimulationOptions o;
  o.gap = gap;
  o.cor = cor;
  o.integrator = s.kind;
  o.impact_law = s.impact_law;
  o.newmark_dt = s.newmark_dt;
  o.free_decay = s.free_decay;
  o.rest_fraction = s.rest_fraction;
  o.max_free_decay = s.max_free_decay;
  return o;
}

Expected<CampaignSpec> LoadCampaign(const std::string& path, const CampaignOverrides& ov) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return Error{path + ": no such file"};
  if (!fs::is_regular_file(path, ec)) return Error{path + ": not a regular file"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot be opened for reading"};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseCampaign(ss.str(), path, ov);
}

namespace {

// The campaign of a config's root map (`variants:` taken out), whose text is `text`. Throws
// ConfigError.
CampaignSpec ParseRoot(const YAML::Node& root, const std::string& text, const std::string& path,
                       const CampaignOverrides& ov) {
  {
    CampaignSpec c;
    c.path = path;
    c.config_text = text;
    const MapReader top(root, "", path);
    const fs::path base = fs::path(path).parent_path();
    if (top.Has("campaign")) {
      const MapReader m = top.Map("campaign");
      c.name = m.String("name", "");
      m.Finish();
    } else {
      top.Node("campaign");
    }
    if (c.name.empty()) c.name = fs::path(path).stem().string();
    c.model = ParseModel(top.Map("model"));
    // The measure first: the design's levels are in its unit.
    if (top.Has("intensity"))
      ParseIntensity(top.Map("intensity"), c.intensity);
    else
      top.Node("intensity");
    ParseDesign(top.Map("design"), c.design, &c.warnings, c.intensity.measure);
    if (c.design.kind == DesignSpec::Kind::kBifurcation) {
      // Harmonic excitation: no records (a records: section would be silently unused).
      if (top.Has("records"))
        top.Fail("records", "a bifurcation design runs no records; remove this section");
    } else {
      ParseRecords(top.Map("records"), base, ov, c.records, &c.warnings);
    }
    if (top.Has("integrator")) {
      const MapReader g = top.Map("integrator");
      const auto kind =
          dynamics::IntegratorKindFromName(g.String("type", dynamics::Name(c.integrator.kind)));
      if (!kind) g.Fail("type", kind.error());
      c.integrator.kind = *kind;
      const auto law =
          dynamics::MakeImpactLaw(g.String("impact_law", c.integrator.impact_law->name()));
      if (!law) g.Fail("impact_law", law.error());
      c.integrator.impact_law = *law;
      c.integrator.newmark_dt = g.Number("dt", c.integrator.newmark_dt);
      if (!(c.integrator.newmark_dt >= 1e-7 && c.integrator.newmark_dt <= 0.1))
        g.Fail("dt", "must be in [1e-7, 0.1] s");
      c.integrator.free_decay = g.Bool("free_decay", c.integrator.free_decay);
      c.integrator.rest_fraction = g.Number("rest_fraction", c.integrator.rest_fraction);
      if (!(c.integrator.rest_fraction > 0 && c.integrator.rest_fraction < 1))
        g.Fail("rest_fraction", "must be in (0, 1)");
      c.integrator.max_free_decay = g.Number("max_free_decay", c.integrator.max_free_decay);
      g.CheckRange("max_free_decay", c.integrator.max_free_decay, 0, kMaxDuration, "s");
      g.Finish();
      if (c.design.kind == DesignSpec::Kind::kBifurcation &&
          c.integrator.kind != dynamics::IntegratorKind::kExact)
        g.Fail("type",
               "a bifurcation design needs the exact integrator (it follows tangents and "
               "stroboscopic times)");
    } else {
      top.Node("integrator");
    }
    if (top.Has("execution")) {
      const MapReader e = top.Map("execution");
      ExecutionSpec& x = c.execution;
      // Lower bounds too: these periods drive the scheduler's and the workers' loops, and a
      // heartbeat of 1e-300 s would make them spin without progress.
      x.heartbeat_s = e.Number("heartbeat_s", x.heartbeat_s);
      e.CheckRange("heartbeat_s", x.heartbeat_s, 0.01, 60, "s");
      x.liveness = e.Integer("liveness", x.liveness);
      if (x.liveness < 1 || x.liveness > 1000) e.Fail("liveness", "must be >= 1 and at most 1000");
      x.lease_s = e.Number("lease_s", x.lease_s);
      e.CheckRange("lease_s", x.lease_s, 1, kMaxDay, "s");
      // Heartbeats renew a lease; one shorter than the liveness window expires under a live worker.
      if (x.lease_s < x.heartbeat_s * x.liveness)
        e.Fail("lease_s", "must be at least heartbeat_s x liveness (" +
                              std::to_string(x.heartbeat_s * x.liveness) +
                              " s), or leases expire between the heartbeats that renew them");
      x.max_attempts = e.Integer("max_attempts", x.max_attempts);
      if (x.max_attempts < 1 || x.max_attempts > 100)
        e.Fail("max_attempts", "must be >= 1 and at most 100");
      x.batch_size = e.Integer("batch_size", x.batch_size);
      if (x.batch_size < 1 || x.batch_size > 1000000)
        e.Fail("batch_size", "must be >= 1 and at most 1000000");
      x.job_timeout_s = e.Number("job_timeout_s", x.job_timeout_s);
      e.CheckRange("job_timeout_s", x.job_timeout_s, 0.01, kMaxDay, "s");
      if (e.Has("verify")) {
        const MapReader v = e.Map("verify");
        x.verify_fraction = v.Number("fraction", x.verify_fraction);
        v.CheckRange("fraction", x.verify_fraction, 0, 1, "");
        if (v.Has("seed")) {
          const double seed = v.Number("seed");
          if (seed < 0 || seed > 9007199254740992.0 || seed != std::floor(seed))
            v.Fail("seed", "must be a whole number in [0, 2^53]");
          x.verify_seed = static_cast<unsigned long long>(seed);
        }
        v.Finish();
      }
      e.Finish();
    } else {
      top.Node("execution");
    }
    if (top.Has("stages")) {
      if (c.design.kind == DesignSpec::Kind::kBifurcation)
        top.Fail("stages", "the analysis stages need a seismic design, not a bifurcation sweep");
      c.stages = ParseStages(top.Map("stages"), &c.records.names, &c.warnings, c.intensity.measure);
    } else {
      top.Node("stages");
    }
    if (top.Has("hazard")) c.hazard = ParseHazard(top.Map("hazard"), base.string());
    if (c.stages.choose_by == "risk" && !c.hazard)
      top.Fail("stages", "fragility.choose_by: risk ranks by the site's hazard: give `hazard:`");
    top.Finish();
    CheckJobBound(top, c);
    return c;
  }
}

// The keys a variant may override: what a result is computed with and the analysis of the
// results. The design, records, intensity measure and execution are the base's, so that every
// variant runs the same designs under the same records at the same levels.
constexpr const char* kVariantKeys[] = {"model", "integrator", "stages"};
constexpr int kMaxVariants = 64;

// `over` deep-merged into `into`: maps key by key, a null value removing the key, anything else
// (a scalar, a list) replacing what was there. The nodes keep their marks: an error in a merged
// value names its line in the file.
void Merge(YAML::Node into, const YAML::Node& over) {
  for (const auto& kv : over) {
    const std::string key = kv.first.Scalar();
    if (kv.second.IsNull()) {
      into.remove(key);
      continue;
    }
    // A const look-up first: operator[] on a key that is absent leaves an undefined entry that a
    // later look-up finds before the one inserted.
    const YAML::Node& lookup = into;
    if (!lookup[key].IsDefined()) {
      into.force_insert(kv.first, kv.second);  // the key's own node: its line for errors
      continue;
    }
    YAML::Node have = into[key];
    if (have.IsMap() && kv.second.IsMap())
      Merge(have, kv.second);
    else
      into[key] = kv.second;
  }
}

// "FILE:LINE: rest" as "FILE:LINE: variants[i] (name): rest".
std::string InVariant(const std::string& message, const std::string& path,
                      const std::string& where) {
  if (message.rfind(path + ":", 0) == 0) {
    const size_t colon = message.find(": ", path.size());
    if (colon != std::string::npos)
      return message.substr(0, colon + 2) + where + ": " + message.substr(colon + 2);
  }
  return where + ": " + message;
}

// Each entry of `variants:` (docs/variants.md) as a campaign of its own: the text parsed afresh
// (so that no variant's merge reaches another's), the entry merged into it, and the result parsed
// with the checks of any campaign.
std::vector<VariantSpec> ParseVariants(const MapReader& top, const std::string& text,
                                       const std::string& path, const CampaignOverrides& ov,
                                       const CampaignSpec& base) {
  const YAML::Node list = top.Node("variants");
  if (!list.IsSequence() || list.size() == 0)
    top.Fail("variants", "must be a list of {name, model?, integrator?, stages?} overrides");
  if (list.size() > static_cast<size_t>(kMaxVariants))
    top.Fail("variants", "at most " + std::to_string(kMaxVariants) + " variants");
  if (base.design.kind == DesignSpec::Kind::kBifurcation ||
      base.design.kind == DesignSpec::Kind::kBenchmark)
    top.Fail("variants",
             "variants compare the decisions of seismic campaigns; this design makes none");
  std::vector<VariantSpec> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = "variants[" + std::to_string(i) + "]";
    if (!list[i].IsMap()) top.FailAt(at, "must be a map {name, model?, integrator?, stages?}");
    const MapReader entry(list[i], at, path);
    VariantSpec v;
    v.name = entry.String("name");
    static const std::regex kName("[A-Za-z0-9][A-Za-z0-9_.-]{0,63}");
    if (!std::regex_match(v.name, kName))
      entry.Fail("name", "'" + v.name +
                             "' is not a variant name (letters, digits, '_', '.', '-', at most 64; "
                             "it names the variant's database file)");
    for (const VariantSpec& o : out)
      if (o.name == v.name) entry.Fail("name", "'" + v.name + "' names two variants");
    YAML::Node fresh = LoadYamlText(text, path);
    YAML::Node over = fresh["variants"][i];
    fresh.remove("variants");
    YAML::Node overrides(YAML::NodeType::Map);
    for (const auto& kv : over) {
      const std::string key = kv.first.Scalar();
      if (key == "name") continue;
      if (std::find(std::begin(kVariantKeys), std::end(kVariantKeys), key) ==
          std::end(kVariantKeys))
        entry.Fail(key,
                   "a variant may override model, integrator and stages; the design, records, "
                   "intensity and execution are the base's, the same for every variant");
      entry.Node(key);
      if (!kv.second.IsMap() && !kv.second.IsNull())
        entry.Fail(key, "must be a map of the keys it overrides");
      const YAML::Node& lookup = fresh;
      if (kv.second.IsNull()) {
        fresh.remove(key);
      } else if (!lookup[key].IsDefined()) {
        fresh.force_insert(kv.first, kv.second);
      } else if (YAML::Node section = fresh[key]; section.IsMap()) {
        Merge(section, kv.second);
      } else {
        fresh[key] = kv.second;
      }
      overrides[key] = kv.second;
    }
    entry.Finish();
    YAML::Emitter flow, emitted;
    flow << YAML::Flow << overrides;
    emitted << fresh;
    v.overrides = flow.c_str();
    const std::string merged = "# variant '" + v.name + "' of " + path + ": the base with " +
                               v.overrides + " merged in (docs/variants.md)\n" + emitted.c_str() +
                               "\n";
    try {
      v.spec = ParseRoot(fresh, merged, path, ov);
    } catch (const ConfigError& e) {
      throw ConfigError(InVariant(e.what(), path, at + " (" + v.name + ")"));
    }
    v.spec.name = base.name + "." + v.name;
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace

// The shortest decimal that reads back as `v` (a design a variant chose, stored as a double).
std::string ShortestDecimal(double v) {
  char b[32];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    if (std::strtod(b, nullptr) == v) break;
  }
  return b;
}

Expected<CampaignSpec> WithAlsoDesigns(const VariantSpec& v,
                                       const std::vector<std::pair<double, double>>& also,
                                       const CampaignOverrides& ov) {
  const std::string& path = v.spec.path;
  try {
    YAML::Node root = LoadYamlText(v.spec.config_text, path);
    YAML::Node list(YAML::NodeType::Sequence);
    // The variant's own stages.ida.also first, then those of `also` it lacks.
    std::vector<std::pair<double, double>> all = v.spec.stages.also_designs;
    for (const auto& d : also)
      if (std::find(all.begin(), all.end(), d) == all.end()) all.push_back(d);
    for (const auto& [gap, cor] : all) {
      YAML::Node pair(YAML::NodeType::Sequence);
      pair.SetStyle(YAML::EmitterStyle::Flow);
      pair.push_back(ShortestDecimal(gap));
      pair.push_back(ShortestDecimal(cor));
      list.push_back(pair);
    }
    if (all.empty()) {
      if (root["stages"] && root["stages"]["ida"]) root["stages"]["ida"].remove("also");
    } else {
      root["stages"]["ida"]["also"] = list;
    }
    YAML::Emitter emitted;
    emitted << root;
    const std::string first = v.spec.config_text.substr(0, v.spec.config_text.find('\n') + 1);
    CampaignSpec c = ParseRoot(root, first + emitted.c_str() + "\n", path, ov);
    c.name = v.spec.name;
    return c;
  } catch (const ConfigError& e) {
    return Error{e.what()};
  } catch (const YAML::Exception& e) {
    return Error{path + ": variant " + v.name + ": " + e.msg};
  }
}

Expected<CampaignSpec> ParseCampaign(const std::string& text, const std::string& path,
                                     const CampaignOverrides& ov) {
  try {
    YAML::Node root = LoadYamlText(text, path);
    // Two `variants:` keys: the first would be taken out and the second refused as unknown.
    if (root.IsMap()) {
      std::vector<int> lines;
      for (const auto& kv : root)
        if (kv.first.IsScalar() && kv.first.Scalar() == "variants")
          lines.push_back(kv.first.Mark().line + 1);
      if (lines.size() > 1)
        throw ConfigError(path + ":" + std::to_string(lines[1]) +
                          ": variants: duplicate key (given at lines " + std::to_string(lines[0]) +
                          " and " + std::to_string(lines[1]) + ")");
    }
    const bool variants = root.IsMap() && root["variants"].IsDefined();
    YAML::Node list;
    if (variants) {
      list = root["variants"];
      root.remove("variants");
    }
    CampaignSpec c = ParseRoot(root, text, path, ov);
    if (variants) {
      YAML::Node with = LoadYamlText(text, path);
      const MapReader top(with, "", path);
      c.variants = ParseVariants(top, text, path, ov, c);
    }
    return c;
  } catch (const ConfigError& e) {
    return Error{e.what()};
  } catch (const YAML::Exception& e) {
    // An accessor that forgot its keyed check: still bad input, at the line yaml-cpp marks.
    return Error{path + (e.mark.is_null() ? "" : ":" + std::to_string(e.mark.line + 1)) + ": " +
                 e.msg};
  } catch (const fs::filesystem_error& e) {
    return Error{path + ": " + e.what()};
  }
}

}  // namespace vida::config
