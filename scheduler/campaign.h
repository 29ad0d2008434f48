// From a validated campaign spec to what the scheduler runs: records loaded and hashed, T1
// and the scale factor of every (record, Sa) pair, the design expanded into jobs with
// content-hashed ids (DESIGN.md), so that the same config never runs a job twice.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "config/campaign_config.h"
#include "engine/motion/intensity.h"
#include "engine/motion/record.h"
#include "proto/messages.h"
#include "store/stage_tables.h"
#include "store/store.h"

namespace vida::scheduler {

// 0.2.0: n_imp counts the rebounds at >= count_speed (0.1 counted every one above v_min), and
// the demand outputs of schema version 2.
inline constexpr const char* kEngineVersion = "vida-engine 0.2.0";

struct LoadedRecord {
  store::RecordRow row;
  motion::Record record;
};

struct PreparedCampaign {
  config::CampaignSpec spec;
  store::CampaignRow row;
  std::vector<LoadedRecord> records;
  std::vector<design::Point> points;  // the design (simulation campaigns)
  nlohmann::json model_json, integrator_json;
  motion::IntensityMeasure intensity;  // resolved (T1 known); row.im_* store it
  long job_count = 0;
  bool benchmark = false;
  bool harmonic = false;  // a bifurcation design: harmonic jobs, no records
  // The site's hazard of Sa at row.period_s (`hazard:`), as Install stores it; empty without.
  std::vector<store::HazardPoint> hazard;
  std::string hazard_source;
};

// The most samples a campaign's records may hold in all: Prepare holds every one in memory
// (8 bytes a sample), the store keeps them, and each worker caches those it runs. 2^27: 1 GiB.
inline constexpr long kMaxSamplesInAll = 1L << 27;

// The bytes of the RECORD message that carries a record of `samples` samples to a worker (its
// header, body and samples frames). Above proto::kMaxMessageBytes no worker over TCP can
// receive it: the connection is dropped, and every job of the record fails.
size_t RecordMessageBytes(const std::string& hash, double dt, const std::string& name,
                          size_t samples);

// Loads and checks everything; writes nothing. Errors are bad input (exit 2): among them a
// record whose RECORD message would not fit in proto::kMaxMessageBytes (about 8.4 million
// samples; the error names the file and the limit), and records beyond kMaxSamplesInAll.
Expected<PreparedCampaign> Prepare(const config::CampaignSpec& spec);

// The campaign's intensity measure (docs/intensity.md) with its periods: sa_t1 at T1 (or at
// intensity.period), sa at its period, sa_avg at `count` periods log-spaced over [from, to]
// (0.2 T1 to 3 T1 for each one left out). Errors name `where` and the key (bad input).
Expected<motion::IntensityMeasure> ResolveIntensity(const config::IntensitySpec& spec, double t1_s,
                                                    const std::string& where);
// campaign.im_measure, im_unit and im_periods_json of a measure.
void SetIntensityColumns(const motion::IntensityMeasure& im, store::CampaignRow& row);

// The content that every job id of a campaign shares (engine, model, integrator).
std::string JobIdPrefix(const store::CampaignRow& row);
// The id of a simulation job (32 hex digits of a SHA-256 of its content). It covers the period
// Sa is measured at and, for a measure other than sa_t1 and sa, the measure and its periods:
// the ids of a Sa campaign are those of a vida before the measures were added.
std::string SimulationJobId(const std::string& prefix, const store::JobRow& job,
                            const store::CampaignRow& campaign);
// The factor that scales a stored record to `level` in the campaign's measure (records.im; a
// version-2 database's records.sa_period_g).
double ScaleTo(const store::RecordRow& record, double level);
// A simulation job of a stage at (gap, COR, level) under one stored record, scaled to the level
// of the campaign's intensity measure, with its id and intensity (the stages that add designs:
// IDA, validation, refinement, the simulated fronts).
store::JobRow StageJob(const std::string& prefix, const store::CampaignRow& campaign,
                       const std::string& stage, long design_point, const std::string& point_kind,
                       const store::RecordRow& record, double gap_m, double cor, double level);

// Inserts a stage's jobs in chunks, so that memory holds one chunk (10,000 jobs) whatever the
// stage's size: in the store's open transaction, which the caller flushes as after
// Store::InsertJobs. Not thread-safe.
class JobInserter {
 public:
  explicit JobInserter(store::Store& st) : st_(st) {}
  // Queues `job`; once an insert has failed the jobs after it are dropped.
  void Add(store::JobRow job);
  // Inserts what is queued; returns how many of the jobs were new, or the first error.
  Expected<long> Finish();

 private:
  static constexpr size_t kChunk = 10000;
  void Insert();
  store::Store& st_;
  std::vector<store::JobRow> queued_;
  long added_ = 0;
  std::optional<Error> error_;
};

// A stored job as the message a worker runs (benchmark options left at their defaults).
proto::Job JobMessage(const store::JobRow& job);

// How a campaign's generated design levels (gap, COR and Sa of a CCD, a grid's range, the IDA's
// levels, the simulated fronts' grid) enter its jobs and their ids: kDecimal, as the decimal
// each stands for (design::DecimalLevel), in a campaign this vida creates; kAsComputed, the
// arithmetic's double, in one created before (store::Store::DecimalDesignLevels), so that a
// resumed campaign finds its jobs under the ids they have.
enum class DesignLevels { kDecimal, kAsComputed };
DesignLevels LevelsOf(bool decimal);
// `v` as the jobs of a campaign with `levels` store it.
double StoredLevel(double v, DesignLevels levels);

// Calls `sink` with the campaign's jobs in chunks (streamed: 100k jobs never sit in memory).
void ForEachJobChunk(const PreparedCampaign& c, size_t chunk,
                     const std::function<void(std::vector<store::JobRow>&)>& sink,
                     DesignLevels levels = DesignLevels::kDecimal);

// A campaign's identity: everything that changes a result, and nothing that does not. In it:
// the engine version, the model (bumper v_min included), the integrator options (impact law,
// Newmark dt, free decay, rest fraction, ...), the intensity measure (the period Sa is measured
// at; for sa_avg, pga and pgv also the measure and its periods), and the content hashes of the
// records (each job's scale follows from them and the measure). Not in it: the design's extent
// (a grid may grow), stages, execution settings, the campaign's name and comments. As JSON:
// {"engine", "model", "integrator", "intensity": {"period_s"[, "measure", "periods_s"]},
// "records": {hash: name}} (the names only label differences; they do not count).
nlohmann::json Identity(const PreparedCampaign& c);
// The identity of the campaign a store holds, from its campaign row and records; null when the
// store holds no campaign.
Expected<nlohmann::json> StoredIdentity(store::Store& store);
// What differs between two identities, one line each, with both sides named:
// "integrator.impact_law: mass_impulse in paper.db, nodal_velocity in paper.yaml". Empty when
// results computed under one are results of the other.
std::vector<std::string> IdentityDifferences(const nlohmann::json& stored,
                                             const nlohmann::json& wanted,
                                             const std::string& stored_name,
                                             const std::string& wanted_name);
// The differences between the campaign `store` holds and `c` (empty when it holds none).
Expected<std::vector<std::string>> DifferencesFromStored(store::Store& store,
                                                         const PreparedCampaign& c);

// Writes the campaign, its records and its jobs to the store, or, when the store holds a
// campaign already (a restart, or a grown design), checks that its identity is this one's and
// adds the jobs that are new. A store holding a campaign of another identity is refused with
// the differences: its results would mix with this one's. Returns the number of new jobs.
Expected<long> Install(store::Store& store, const PreparedCampaign& c);

}  // namespace vida::scheduler
