#include "worker/job_runner.h"

#include <chrono>
#include <thread>

#include "engine/chaos/chaos.h"
#include "engine/common/format.h"
#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/simulation.h"
#include "engine/model/structure.h"
#include "proto/model_json.h"

namespace vida::worker {

namespace {

JobOutcome Failure(const std::string& job, bool retryable, const std::string& msg) {
  JobOutcome o;
  o.job = job;
  o.retryable = retryable;
  o.message = msg;
  return o;
}

JobOutcome Success(proto::Result r) {
  JobOutcome o;
  o.job = r.job;
  o.result = std::move(r);
  return o;
}

// The engine of one campaign's model and integrator options.
class EngineRunner final : public JobRunner {
 public:
  EngineRunner(model::Structure structure, dynamics::SimulationOptions options, Options o)
      : structure_(std::move(structure)),
        options_(std::move(options)),
        o_(o),
        clock_(o.clock ? *o.clock : SystemClock::Default()) {}
  // The integrator keeps a reference to structure_: built once the runner has its place.
  void Build() { integrator_ = dynamics::MakeIntegrator(structure_, options_.integrator); }

  JobOutcome Run(const proto::Job& job, const motion::Record* record,
                 double timeout_s) const override;

 private:
  model::Structure structure_;
  std::unique_ptr<dynamics::Integrator> integrator_;
  dynamics::SimulationOptions options_;
  Options o_;
  const Clock& clock_;
};

}  // namespace

Expected<std::shared_ptr<const JobRunner>> JobRunner::Make(const nlohmann::json& model,
                                                           const nlohmann::json& integrator,
                                                           Options options) {
  auto spec = proto::ModelFromJson(model);
  if (!spec) return Error{spec.error()};
  auto opt = proto::IntegratorFromJson(integrator);
  if (!opt) return Error{opt.error()};
  auto s = model::Structure::Build(*spec);
  if (!s) return Error{"invalid model: " + s.error()};
  auto r = std::make_shared<EngineRunner>(std::move(s).value(), *opt, options);
  r->Build();
  return std::shared_ptr<const JobRunner>(std::move(r));
}

JobOutcome EngineRunner::Run(const proto::Job& j, const motion::Record* record,
                             double timeout_s) const {
  const std::string over = "time limit of " + Num(timeout_s) + " s exceeded";
  try {
    if (j.kind == "benchmark") {
      const double bench_start = clock_.Monotonic();
      if (!o_.allow_test_jobs)
        return Failure(j.id, false,
                       "test job refused: this worker runs benchmark jobs only when started "
                       "with --allow-test-jobs");
      // The benchmark's work is a sleep, cut short at the time limit like a simulation.
      if (j.work_s > 0 && !o_.referee)
        std::this_thread::sleep_for(std::chrono::duration<double>(std::min(j.work_s, timeout_s)));
      if (j.work_s > timeout_s)
        return Failure(j.id, false, over + " (benchmark work of " + Num(j.work_s) + " s)");
      proto::Result r;
      r.job = j.id;
      r.cpu_s = clock_.Monotonic() - bench_start;
      return Success(std::move(r));
    }
    const double start = clock_.Monotonic();
    dynamics::SimulationOptions opt = options_;
    opt.gap = j.gap;
    opt.cor = j.cor;
    opt.clock = &clock_;
    opt.deadline = clock_.Monotonic() + timeout_s;
    dynamics::SimulationResult s;
    std::optional<proto::Result::Harmonic> harmonic;
    if (j.kind == "harmonic") {
      const auto* exact = dynamic_cast<const dynamics::ExactIntegrator*>(integrator_.get());
      if (!exact) return Failure(j.id, false, "harmonic jobs need the exact integrator");
      const proto::HarmonicSpec& h = *j.harmonic;
      const chaos::Harmonic ex{h.amplitude, h.frequency, h.samples_per_period};
      if (auto v = chaos::Validate(ex); !v)
        return Failure(j.id, false, "harmonic job: " + v.error());
      chaos::PoincareResult p =
          chaos::Stroboscopic(*exact, opt, ex, {h.transient_periods, h.kept_periods});
      if (p.totals.timed_out) return Failure(j.id, false, over + " (" + p.message + ")");
      if (!p.ok) return Failure(j.id, false, "simulation failed: " + p.message);
      s = p.totals;
      proto::Result::Harmonic out;
      out.orbit_period = p.period;
      out.n_imp_kept = p.n_imp;
      for (size_t k = 0; k < p.disp.size(); ++k) {
        out.poincare.push_back(p.disp[k]);
        out.poincare.push_back(p.vel[k]);
      }
      harmonic = std::move(out);
    } else {
      if (!record) return Failure(j.id, false, "no record for a simulation job");
      s = integrator_->Run(motion::Scaled(*record, j.scale), opt, {});
      if (s.timed_out) return Failure(j.id, false, over + " (" + s.message + ")");
      if (!s.ok) return Failure(j.id, false, "simulation failed: " + s.message);
    }
    proto::Result r;
    r.harmonic = std::move(harmonic);
    r.job = j.id;
    static_cast<dynamics::Outputs&>(r) = s;  // every engine output (result_schema.h)
    r.cpu_s = clock_.Monotonic() - start;
    return Success(std::move(r));
  } catch (const std::exception& e) {
    return Failure(j.id, true, std::string("worker error: ") + e.what());
  } catch (...) {
    return Failure(j.id, true, "worker error: an exception that is not a std::exception");
  }
}

}  // namespace vida::worker
