#include "scheduler/campaign.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "config/record_io.h"
#include "engine/common/format.h"
#include "engine/model/structure.h"
#include "engine/motion/spectrum.h"
#include "engine/motion/synthetic.h"
#include "proto/hash.h"
#include "proto/model_json.h"
#include "store/reads.h"

namespace vida::scheduler {

namespace {

LoadedRecord Describe(motion::Record rec, const std::string& source, double period,
                      const motion::IntensityMeasure& im) {
  LoadedRecord l;
  l.row.hash = proto::RecordHash(rec.dt, rec.accel);
  l.row.name = rec.name;
  l.row.source = source;
  l.row.description = rec.description;
  l.row.dt_s = rec.dt;
  l.row.npts = static_cast<long>(rec.accel.size());
  l.row.duration_s = motion::Duration(rec);
  l.row.pga_g = motion::PgaG(rec);
  l.row.sa_period_g = motion::PseudoSpectralAcceleration(rec, period) / motion::kStandardGravity;
  l.row.im = motion::IntensityOf(rec, im);
  l.record = std::move(rec);
  return l;
}

bool IsSa(motion::Measure m) { return m == motion::Measure::kSaT1 || m == motion::Measure::kSa; }

// The "intensity" member of a campaign's identity.
nlohmann::json IntensityIdentity(double period_s, const motion::IntensityMeasure& im) {
  nlohmann::json j = {{"period_s", period_s}};
  if (!IsSa(im.measure)) {
    j["measure"] = motion::MeasureName(im.measure);
    j["periods_s"] = im.periods;
  }
  return j;
}

// The record's earthquake and station (none of it is part of its identity, the hash).
void SetMetadata(store::RecordRow& row, const config::RecordMetadata& m) {
  row.event = m.event;
  row.event_date = m.date;
  if (m.year) row.event_year = *m.year;
  row.station = m.station;
  row.component = m.component;
  row.magnitude = m.magnitude;
  row.metadata_source = m.source;
}

// The length of a record's hash (proto::RecordHash: SHA-256, in hex).
constexpr size_t kHashDigits = 64;

// The error for a record of `samples` samples that no RECORD message can carry, or "". `what`
// names the record ("FILE (records)").
std::string TooLargeForOneMessage(const std::string& what, const std::string& hash, double dt,
                                  const std::string& name, size_t samples,
                                  const std::string& advice) {
  const size_t bytes = RecordMessageBytes(hash, dt, name, samples);
  if (bytes <= proto::kMaxMessageBytes) return "";
  const size_t most = (proto::kMaxMessageBytes - RecordMessageBytes(hash, dt, name, 0)) / 8;
  return what + ": " + std::to_string(samples) + " samples make a RECORD message of " +
         std::to_string(bytes) + " bytes, above the limit of one message, " +
         std::to_string(proto::kMaxMessageBytes) +
         " bytes (64 MiB): no worker could receive it. A record may have at most " +
         std::to_string(most) + " samples: " + advice;
}

// The error once the records hold more than kMaxSamplesInAll samples, or "".
std::string TooManySamples(const std::string& what, long samples) {
  if (samples <= kMaxSamplesInAll) return "";
  return what + ": the records would hold " + std::to_string(samples) +
         " samples in all, above the " + std::to_string(kMaxSamplesInAll) + " (" +
         std::to_string(kMaxSamplesInAll * 8 >> 20) +
         " MiB) a campaign may hold in memory: give fewer or shorter records";
}

}  // namespace

size_t RecordMessageBytes(const std::string& hash, double dt, const std::string& name,
                          size_t samples) {
  proto::Record empty;
  empty.hash = hash;
  empty.dt = dt;
  empty.name = name;
  size_t bytes = 0;
  for (const std::string& frame : proto::Encode(empty)) bytes += frame.size();
  return bytes + samples * sizeof(double);
}

Expected<motion::IntensityMeasure> ResolveIntensity(const config::IntensitySpec& spec, double t1,
                                                    const std::string& where) {
  motion::IntensityMeasure im{spec.measure, {}};
  switch (spec.measure) {
    case motion::Measure::kSaT1:
    case motion::Measure::kSa:
      im.periods = {spec.period.value_or(t1)};
      // sa_t1 with a period of its own is Sa at that period (its ids are the same either way).
      if (spec.period) im.measure = motion::Measure::kSa;
      break;
    case motion::Measure::kSaAvg: {
      const double from = spec.from.value_or(0.2 * t1), to = spec.to.value_or(3.0 * t1);
      if (!(to > from))
        return Error{where + ": intensity.periods: from " + Num(from, 17) + " s must be below to " +
                     Num(to, 17) +
                     " s (left out, from is 0.2 T1 and to is 3 T1, T1 = " + Num(t1, 17) + " s)"};
      im.periods = motion::LogSpacedPeriods(from, to, spec.count);
      break;
    }
    case motion::Measure::kPga:
    case motion::Measure::kPgv:
      break;
  }
  return im;
}

void SetIntensityColumns(const motion::IntensityMeasure& im, store::CampaignRow& row) {
  row.im_measure = motion::MeasureName(im.measure);
  row.im_unit = motion::MeasureUnit(im.measure);
  std::string periods = "[";
  for (size_t i = 0; i < im.periods.size(); ++i) periods += (i ? "," : "") + Num(im.periods[i], 17);
  row.im_periods_json = periods + "]";
}

double ScaleTo(const store::RecordRow& record, double level) {
  return level / record.im.value_or(record.sa_period_g);
}

std::string JobIdPrefix(const store::CampaignRow& row) {
  return std::string("vida-job/1|") + kEngineVersion + "|" + row.model_hash + "|" +
         proto::Sha256Hex(row.integrator_json);
}

store::JobRow StageJob(const std::string& prefix, const store::CampaignRow& campaign,
                       const std::string& stage, long design_point, const std::string& point_kind,
                       const store::RecordRow& record, double gap_m, double cor, double level) {
  store::JobRow job;
  job.stage = stage;
  job.design_point = design_point;
  job.point_kind = point_kind;
  job.record_hash = record.hash;
  job.gap_m = gap_m;
  job.cor = cor;
  job.sa_g = level;
  job.scale_factor = ScaleTo(record, level);
  if (record.im) job.im = job.scale_factor * *record.im;
  job.id = SimulationJobId(prefix, job, campaign);
  return job;
}

std::string SimulationJobId(const std::string& prefix, const store::JobRow& j,
                            const store::CampaignRow& campaign) {
  std::string content = prefix + "|" + j.stage + "|" + j.record_hash + "|" + Num(j.gap_m, 17) +
                        "|" + Num(j.cor, 17) + "|" + Num(j.sa_g, 17) + "|" +
                        Num(j.scale_factor, 17) + "|" + Num(campaign.period_s, 17);
  // sa_t1 and sa (and a version-2 campaign, which has no measure stored) add nothing.
  if (campaign.im_measure && *campaign.im_measure != "sa_t1" && *campaign.im_measure != "sa")
    content += "|" + *campaign.im_measure + "|" + campaign.im_periods_json.value_or("[]");
  return proto::Sha256Hex(content).substr(0, 32);
}

void JobInserter::Add(store::JobRow job) {
  if (error_) return;
  queued_.push_back(std::move(job));
  if (queued_.size() >= kChunk) Insert();
}

void JobInserter::Insert() {
  auto n = st_.InsertJobs(queued_);
  queued_.clear();
  if (!n) {
    error_ = Error{n.error()};
    return;
  }
  added_ += *n;
}

Expected<long> JobInserter::Finish() {
  if (!error_ && !queued_.empty()) Insert();
  if (error_) return *error_;
  return added_;
}

proto::Job JobMessage(const store::JobRow& r) {
  proto::Job j;
  j.id = r.id;
  j.kind = r.kind;
  j.record = r.record_hash;
  j.gap = r.gap_m;
  j.cor = r.cor;
  j.sa = r.sa_g;
  j.scale = r.scale_factor;
  if (r.harmonic) {
    j.harmonic = proto::HarmonicSpec{r.harmonic->amplitude_ms2, r.harmonic->frequency_hz,
                                     r.harmonic->samples_per_period, r.harmonic->transient_periods,
                                     r.harmonic->kept_periods};
  }
  return j;
}

Expected<PreparedCampaign> Prepare(const config::CampaignSpec& spec) {
  PreparedCampaign c;
  c.spec = spec;
  auto structure = model::Structure::Build(spec.model);
  if (!structure) return Error{spec.path + ": model: " + structure.error()};
  c.benchmark = spec.design.kind == config::DesignSpec::Kind::kBenchmark;
  c.model_json = proto::ModelToJson(spec.model);
  c.integrator_json = proto::IntegratorToJson(config::SimulationOptionsFor(spec.integrator, 1, 0));
  c.row.name = spec.name;
  c.row.config_path = spec.path;
  c.row.config_text = spec.config_text;
  c.row.config_hash = proto::Sha256Hex(spec.config_text);
  c.row.model_json = c.model_json.dump();
  c.row.integrator_json = c.integrator_json.dump();
  c.row.model_hash = proto::Sha256Hex(c.row.model_json);
  c.row.engine_version = kEngineVersion;
  c.row.t1_s = structure->t1();
  auto intensity = ResolveIntensity(spec.intensity, c.row.t1_s, spec.path);
  if (!intensity) return Error{intensity.error()};
  c.intensity = *intensity;
  // Where Sa is measured: the measure's period for sa_t1 and sa, T1 for the others (records'
  // sa_period_g, the report's spectra).
  c.row.period_s = IsSa(c.intensity.measure) ? c.intensity.periods[0] : c.row.t1_s;
  SetIntensityColumns(c.intensity, c.row);
  if (spec.hazard) {
    // A hazard curve is of Sa at one period: the campaign's levels must be that Sa.
    if (c.intensity.measure != motion::Measure::kSaT1 &&
        c.intensity.measure != motion::Measure::kSa)
      return Error{spec.path + ": " + spec.hazard->key +
                   ": a hazard curve of Sa(T) needs intensity.measure sa_t1 or sa (the campaign's "
                   "is " +
                   motion::MeasureName(c.intensity.measure) + ")"};
    auto curve = config::SiteHazard(*spec.hazard, c.row.period_s, 0.05);
    if (!curve) return Error{spec.path + ": " + curve.error()};
    for (size_t i = 0; i < curve->sa().size(); ++i)
      c.hazard.push_back({curve->sa()[i], curve->rate()[i]});
    c.hazard_source = spec.hazard->kind == config::HazardSpec::Kind::kCurve ? spec.hazard->curve
                      : spec.hazard->kind == config::HazardSpec::Kind::kNtcGrid
                          ? "NTC grid " + spec.hazard->grid
                          : std::string("NTC parameters per return period");
  }
  if (c.benchmark) {
    c.job_count = spec.design.benchmark_jobs;
    return c;
  }
  if (spec.design.kind == config::DesignSpec::Kind::kBifurcation) {
    c.harmonic = true;
    c.job_count = spec.design.bifurcation.points;
    return c;
  }
  long samples = 0;  // of the records so far
  for (const config::RecordFile& f : spec.records.files) {
    auto r = config::ReadRecord(f.path, f.format);
    if (!r) return Error{r.error()};
    const std::string what = f.path + " (" + spec.path + ": records)";
    // A record's hash is 64 hex digits, whatever its samples.
    if (auto e = TooLargeForOneMessage(what, std::string(kHashDigits, '0'), r->dt, r->name,
                                       r->accel.size(), "resample it to a larger dt, or cut it");
        !e.empty())
      return Error{e};
    samples += static_cast<long>(r->accel.size());
    if (auto e = TooManySamples(what, samples); !e.empty()) return Error{e};
    auto meta = config::RecordMetadataFor(f.path, f.format, *r);
    if (!meta) return Error{meta.error()};
    c.records.push_back(Describe(std::move(r).value(), f.path, c.row.period_s, c.intensity));
    SetMetadata(c.records.back().row, *meta);
  }
  if (spec.records.synthetic) {
    const config::SyntheticRecords& s = *spec.records.synthetic;
    // Checked before any is generated: the generator makes llround(duration / dt) + 1 samples.
    const auto n = static_cast<size_t>(std::llround(s.duration / s.dt)) + 1;
    const std::string what = spec.path + ": records.synthetic.duration";
    if (auto e = TooLargeForOneMessage(what, std::string(kHashDigits, '0'), s.dt,
                                       motion::SyntheticName(s.seed + s.count - 1), n,
                                       Num(s.duration) + " s at dt " + Num(s.dt) +
                                           " s: give a larger dt or a shorter duration");
        !e.empty())
      return Error{e};
    samples += static_cast<long>(n) * s.count;
    if (auto e = TooManySamples(spec.path + ": records.synthetic.count", samples); !e.empty())
      return Error{e};
    auto target = motion::TargetSpectrum::Ntc(s.target);
    if (!target) return Error{spec.path + ": records.synthetic.target: " + target.error()};
    for (int i = 0; i < s.count; ++i) {
      motion::SyntheticOptions o;
      o.duration = s.duration;
      o.dt = s.dt;
      o.seed = s.seed + static_cast<std::uint64_t>(i);
      motion::SyntheticResult g = motion::GenerateSynthetic(*target, o);
      c.records.push_back(Describe(std::move(g.record), "synthetic seed " + std::to_string(o.seed),
                                   c.row.period_s, c.intensity));
      c.records.back().row.metadata_source = "generator";  // its description says which
    }
  }
  for (const LoadedRecord& r : c.records) {
    if (!(*r.row.im > 0))
      return Error{r.row.source + ": zero " + motion::MeasureLabel(c.intensity) +
                   (IsSa(c.intensity.measure) ? " at T = " + Num(c.row.period_s, 17) + " s" : "") +
                   " (intensity." + motion::MeasureName(c.intensity.measure) +
                   "): it cannot be scaled"};
  }
  const config::DesignSpec& d = spec.design;
  c.points = d.kind == config::DesignSpec::Kind::kCcd
                 ? design::CentralComposite(d.gap, d.cor, d.sa, d.variant, d.alpha, d.center_points)
                 : design::Grid(d.gap_values, d.cor_values, d.sa_values);
  c.job_count = static_cast<long>(c.points.size() * c.records.size());
  return c;
}

DesignLevels LevelsOf(bool decimal) {
  return decimal ? DesignLevels::kDecimal : DesignLevels::kAsComputed;
}

double StoredLevel(double v, DesignLevels levels) {
  return levels == DesignLevels::kDecimal ? design::DecimalLevel(v) : v;
}

void ForEachJobChunk(const PreparedCampaign& c, size_t chunk,
                     const std::function<void(std::vector<store::JobRow>&)>& sink,
                     DesignLevels levels) {
  std::vector<store::JobRow> buf;
  buf.reserve(chunk);
  auto push = [&](store::JobRow j) {
    buf.push_back(std::move(j));
    if (buf.size() >= chunk) {
      sink(buf);
      buf.clear();
    }
  };
  const std::string common = JobIdPrefix(c.row);
  if (c.benchmark) {
    for (long i = 0; i < c.job_count; ++i) {
      store::JobRow j;
      j.kind = "benchmark";
      j.design_point = i;
      j.point_kind = "benchmark";
      j.id = proto::Sha256Hex(common + "|benchmark|" + c.row.name + "|" + std::to_string(i))
                 .substr(0, 32);
      push(std::move(j));
    }
  } else if (c.harmonic) {
    const config::BifurcationSpec& b = c.spec.design.bifurcation;
    for (int i = 0; i < b.points; ++i) {
      const chaos::Harmonic h = b.Point(i);
      store::JobRow j;
      j.kind = "harmonic";
      j.design_point = i;
      j.point_kind = "bifurcation";
      j.gap_m = b.gap;
      j.cor = b.cor;
      j.sa_g = 0;
      j.scale_factor = 1;
      j.harmonic = store::HarmonicJob{h.amplitude, h.frequency, h.samples_per_period,
                                      b.periods.transient_periods, b.periods.kept_periods};
      j.id = proto::Sha256Hex(common + "|harmonic|" + Num(b.gap, 17) + "|" + Num(b.cor, 17) + "|" +
                              Num(h.amplitude, 17) + "|" + Num(h.frequency, 17) + "|" +
                              std::to_string(h.samples_per_period) + "|" +
                              std::to_string(b.periods.transient_periods) + "|" +
                              std::to_string(b.periods.kept_periods))
                 .substr(0, 32);
      push(std::move(j));
    }
  } else {
    for (size_t p = 0; p < c.points.size(); ++p) {
      const design::Point& pt = c.points[p];
      for (const LoadedRecord& r : c.records) {
        store::JobRow j;
        j.design_point = static_cast<long>(p);
        j.point_kind = pt.kind;
        j.record_hash = r.row.hash;
        j.gap_m = StoredLevel(pt.gap, levels);
        j.cor = StoredLevel(pt.cor, levels);
        j.sa_g = StoredLevel(pt.sa, levels);
        j.scale_factor = ScaleTo(r.row, j.sa_g);
        if (r.row.im) j.im = j.scale_factor * *r.row.im;
        j.id = SimulationJobId(common, j, c.row);
        push(std::move(j));
      }
    }
  }
  if (!buf.empty()) sink(buf);
}

nlohmann::json Identity(const PreparedCampaign& c) {
  nlohmann::json records = nlohmann::json::object();
  for (const LoadedRecord& r : c.records) records[r.row.hash] = r.row.name;
  return {{"engine", c.row.engine_version},
          {"model", c.model_json},
          {"integrator", c.integrator_json},
          {"intensity", IntensityIdentity(c.row.period_s, c.intensity)},
          {"records", records}};
}

Expected<nlohmann::json> StoredIdentity(store::Store& st) {
  auto row = st.Campaign();
  if (!row) return Error{row.error()};
  if (!*row) return nlohmann::json();
  auto recs = store::Records(st);
  if (!recs) return Error{recs.error()};
  nlohmann::json records = nlohmann::json::object();
  for (const store::RecordRow& r : *recs) records[r.hash] = r.name;
  const store::CampaignRow& c = **row;
  auto im = store::CampaignIntensity(c);
  if (!im) return Error{st.path() + ": " + im.error()};
  try {
    return nlohmann::json{{"engine", c.engine_version},
                          {"model", nlohmann::json::parse(c.model_json)},
                          {"integrator", nlohmann::json::parse(c.integrator_json)},
                          {"intensity", IntensityIdentity(c.period_s, *im)},
                          {"records", records}};
  } catch (const nlohmann::json::exception& e) {
    return Error{st.path() + ": the stored campaign is damaged: " + e.what()};
  }
}

namespace {

std::string Shown(const nlohmann::json& v) {
  if (v.is_null()) return "(absent)";
  return v.is_string() ? v.get<std::string>() : v.dump();
}

// "records: 2 only in paper.db (a.AT2, b.AT2), 1 only in paper.yaml (c.AT2)": the record sets
// by content; a renamed file with the same samples is the same record.
std::string RecordDifference(const nlohmann::json& a, const nlohmann::json& b,
                             const std::string& a_name, const std::string& b_name) {
  auto only = [](const nlohmann::json& x, const nlohmann::json& y, const std::string& where) {
    std::vector<std::string> names;
    for (auto it = x.begin(); it != x.end(); ++it)
      if (!y.contains(it.key()))
        names.push_back(it.value().get<std::string>() + " " + it.key().substr(0, 8));
    if (names.empty()) return std::string();
    std::string s = std::to_string(names.size()) + " only in " + where + " (";
    for (size_t i = 0; i < names.size() && i < 4; ++i) s += (i ? ", " : "") + names[i];
    return s + (names.size() > 4 ? ", ...)" : ")");
  };
  const std::string x = only(a, b, a_name), y = only(b, a, b_name);
  if (x.empty() && y.empty()) return "";
  return "records (by content): " + x + (x.empty() || y.empty() ? "" : ", ") + y;
}

}  // namespace

std::vector<std::string> IdentityDifferences(const nlohmann::json& stored,
                                             const nlohmann::json& wanted,
                                             const std::string& stored_name,
                                             const std::string& wanted_name) {
  std::vector<std::string> out;
  nlohmann::json a = stored, b = wanted;
  const nlohmann::json ra = a.value("records", nlohmann::json::object());
  const nlohmann::json rb = b.value("records", nlohmann::json::object());
  a.erase("records");
  b.erase("records");
  // JSON Patch (RFC 6902) from one to the other: each operation is one differing value.
  for (const nlohmann::json& op : nlohmann::json::diff(a, b)) {
    const nlohmann::json::json_pointer at(op["path"].get<std::string>());
    std::string key = at.to_string().substr(1);
    std::replace(key.begin(), key.end(), '/', '.');
    const nlohmann::json before = a.contains(at) ? a[at] : nlohmann::json();
    const nlohmann::json after = b.contains(at) ? b[at] : nlohmann::json();
    out.push_back(key + ": " + Shown(before) + " in " + stored_name + ", " + Shown(after) + " in " +
                  wanted_name);
  }
  if (const std::string r = RecordDifference(ra, rb, stored_name, wanted_name); !r.empty())
    out.push_back(r);
  return out;
}

Expected<std::vector<std::string>> DifferencesFromStored(store::Store& st,
                                                         const PreparedCampaign& c) {
  auto stored = StoredIdentity(st);
  if (!stored) return Error{stored.error()};
  if (stored->is_null()) return std::vector<std::string>();
  const std::string db = std::filesystem::path(st.path()).filename().string();
  const std::string config = std::filesystem::path(c.spec.path).filename().string();
  return IdentityDifferences(*stored, Identity(c), db, config.empty() ? "the config" : config);
}

constexpr long kExpansionCacheKiB = 128 * 1024;
// The page cache of a fresh expansion, which defers the id index: the rows append (a few pages
// at the table's end), and SQLite's sorter, which builds the index, keeps runs of up to the
// cache's size in memory besides the cache itself. 64 MiB makes at most 16 runs of the ids of
// 10^7 jobs (~0.5 GB), which the sorter merges in one pass, and a peak RSS of 155 MB at 10^7
// jobs (128 MiB: 270 MB at 2 * 10^6 jobs).
constexpr long kDeferredExpansionCacheKiB = 64 * 1024;

Expected<long> Install(store::Store& st, const PreparedCampaign& c) {
  auto existing = st.Campaign();
  if (!existing) return Error{existing.error()};
  if (*existing) {
    auto differences = DifferencesFromStored(st, c);
    if (!differences) return Error{differences.error()};
    if (!differences->empty()) {
      std::string m = st.path() + ": holds campaign '" + (*existing)->name +
                      "' computed with other inputs than " + c.spec.path +
                      "; its results would mix with this one's:";
      for (const std::string& d : *differences) m += "\n  " + d;
      return Error{m};
    }
  } else if (auto r = st.CreateCampaign(c.row); !r) {
    return Error{r.error()};
  }
  for (const LoadedRecord& r : c.records) VIDA_RETURN_IF_ERROR(st.PutRecord(r.row, r.record.accel));
  if (!c.hazard.empty())
    if (auto h = store::ReplaceHazardCurve(st, c.hazard, c.hazard_source); !h)
      return Error{h.error()};
  long added = 0;
  std::string error;
  // Streamed: chunks of 10,000 jobs, committed every 100,000 (a campaign of 10^7 jobs never
  // holds them in memory, nor its whole expansion in one transaction; a re-run inserts only the
  // jobs an interrupted expansion did not).
  long chunks = 0;
  // Each job's id goes into the jobs' unique index at a random place (ids are hashes): with
  // SQLite's 2 MB page cache most inserts into a large campaign's index read and write a page
  // that is not cached. 128 MiB while expanding (released after) holds the index of a few
  // million jobs: 3 * 10^6 benchmark jobs expanded in 37.8 s instead of 63.8 s, 10^7 in 233 s
  // instead of 1,040 s (docs/performance.md). A fresh campaign defers the index instead: its rows
  // append in seq order and the index is built by one sort at the end (docs/performance.md,
  // "Inserts that do not slow with the table").
  auto cache = st.CacheKiB();
  if (!cache) return Error{cache.error()};
  auto decimal = st.DecimalDesignLevels();
  if (!decimal) return Error{decimal.error()};
  auto deferred = st.DeferJobIdIndex();
  if (!deferred) return Error{deferred.error()};
  VIDA_RETURN_IF_ERROR(st.SetCacheKiB(
      std::max(*cache, *deferred ? kDeferredExpansionCacheKiB : kExpansionCacheKiB)));
  ForEachJobChunk(
      c, 10000,
      [&](std::vector<store::JobRow>& jobs) {
        if (!error.empty()) return;
        auto n = st.InsertJobs(jobs);
        if (!n) {
          error = n.error();
          return;
        }
        added += *n;
        if (++chunks % 10 == 0)
          if (auto f = st.Flush(); !f) error = f.error();
      },
      LevelsOf(*decimal));
  if (*deferred && error.empty()) {
    // Interrupted before this commits, the index is built by the next Store::Open.
    auto repeats = st.BuildJobIdIndex();
    if (repeats)
      added -= *repeats;
    else
      error = repeats.error();
  }
  if (auto r = st.SetCacheKiB(*cache); !r && error.empty()) error = r.error();
  if (!error.empty()) return Error{error};
  VIDA_RETURN_IF_ERROR(st.Flush());
  return added;
}

}  // namespace vida::scheduler
