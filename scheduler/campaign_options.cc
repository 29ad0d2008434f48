#include "scheduler/campaign_options.h"

#include <nlohmann/json.hpp>

namespace vida::scheduler {

std::function<proto::Job(const store::JobRow&)> JobMaker(const config::DesignSpec& design) {
  return [work_s = design.benchmark_work_s](const store::JobRow& r) {
    proto::Job j = JobMessage(r);
    if (r.kind == "benchmark") j.work_s = work_s;
    return j;
  };
}

SchedulerOptions CampaignOptions(const PreparedCampaign& c, const std::string& bind) {
  SchedulerOptions o;
  o.bind = bind;
  o.execution = c.spec.execution;
  o.campaign_name = c.row.name;
  o.model_json = c.model_json;
  o.integrator_json = c.integrator_json;
  o.prefetch_per_thread = c.benchmark && c.spec.design.benchmark_work_s == 0 ? 256 : 2;
  o.make_job = JobMaker(c.spec.design);
  return o;
}

SchedulerOptions StoredCampaignOptions(const store::CampaignRow& stored, const std::string& bind) {
  SchedulerOptions o;
  o.bind = bind;
  o.campaign_name = stored.name;
  o.model_json = nlohmann::json::parse(stored.model_json);
  o.integrator_json = nlohmann::json::parse(stored.integrator_json);
  o.make_job = JobMessage;
  return o;
}

}  // namespace vida::scheduler
