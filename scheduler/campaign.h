// From a validated campaign spec to what the scheduler runs: records loaded and hashed, T1
// and the scale factor of every (record, Sa) pair, the design expanded into jobs with
// content-hashed ids (DESIGN.md), so that the same config never runs a job twice.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/campaign_config.h"
#include "engine/motion/record.h"
#include "proto/messages.h"
#include "store/store.h"

namespace vida::scheduler {

inline constexpr const char* kEngineVersion = "vida-engine 0.1.0";

struct LoadedRecord {
  store::RecordRow row;
  motion::Record record;
};

struct PreparedCampaign {
  config::CampaignSpec spec;
  store::CampaignRow row;
  std::vector<LoadedRecord> records;
  std::vector<design::Point> points;   // the design (simulation campaigns)
  nlohmann::json model_json, integrator_json;
  long job_count = 0;
  bool benchmark = false;
  bool harmonic = false;               // a bifurcation design: harmonic jobs, no records
};

// Loads and checks everything; writes nothing. Errors are bad input (exit 2).
Expected<PreparedCampaign> Prepare(const config::CampaignSpec& spec);

// The content that every job id of a campaign shares (engine, model, integrator).
std::string JobIdPrefix(const store::CampaignRow& row);
// The id of a simulation job (32 hex digits of a SHA-256 of its content).
std::string SimulationJobId(const std::string& prefix, const store::JobRow& job, double period_s);

// A stored job as the message a worker runs (benchmark options left at their defaults).
proto::Job JobMessage(const store::JobRow& job);

// Calls `sink` with the campaign's jobs in chunks (streamed: 100k jobs never sit in memory).
void ForEachJobChunk(const PreparedCampaign& c, size_t chunk,
                     const std::function<void(std::vector<store::JobRow>&)>& sink);

// Writes the campaign, its records and its jobs to the store, or checks that the store holds
// this campaign already (a restart). Returns the number of jobs that were new.
Expected<long> Install(store::Store& store, const PreparedCampaign& c);

}  // namespace vida::scheduler
