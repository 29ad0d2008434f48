#include "engine/dynamics/simulate.h"

#include <cmath>

#include "engine/model/structure.h"
#include "engine/motion/spectrum.h"

namespace vida::dynamics {

BumperSet::BumperSet(const model::Structure& s) : dof(s.bumper_dofs()) {
  for (const model::BumperSpec& b : s.spec().bumpers) {
    node.push_back(b.node);
    v_min.push_back(b.v_min);
    count_speed.push_back(b.count_speed);
    episode_gap.push_back(b.episode_gap.value_or(s.t1() / 4));
    count_dt.push_back(b.count_dt);
    gap.push_back(b.gap);
    cor.push_back(b.cor);
  }
}

std::vector<double> BumperSet::Gaps(const SimulationOptions& o) const {
  std::vector<double> out;
  for (const std::optional<double>& g : gap) out.push_back(g.value_or(o.gap));
  return out;
}

std::vector<double> BumperSet::Cors(const SimulationOptions& o) const {
  std::vector<double> out;
  for (const std::optional<double>& c : cor) out.push_back(c.value_or(o.cor));
  return out;
}

std::vector<BumperTally> BumperSet::Tallies() const {
  std::vector<BumperTally> out(size());
  for (size_t b = 0; b < size(); ++b) out[b].node = node[b];
  return out;
}

Status Validate(const SimulationOptions& o) {
  if (!(std::isfinite(o.gap) && o.gap > 0)) return Error{"gap: must be > 0 (m)"};
  if (!(o.cor >= 0 && o.cor <= 1)) return Error{"cor: must be in [0, 1]"};
  if (o.impact_law == nullptr) return Error{"impact_law: must be one of " + ImpactLawList()};
  if (!(o.newmark_dt > 0)) return Error{"newmark dt: must be > 0 (s)"};
  if (!(o.rest_fraction > 0 && o.rest_fraction < 1))
    return Error{"rest_fraction: must be in (0, 1)"};
  if (!(o.max_free_decay >= 0)) return Error{"max_free_decay: must be >= 0 (s)"};
  return Status::Ok();
}

Expected<SimulationReport> Simulate(const model::Structure& s, const motion::Record& record,
                                    const Intensity& in, const SimulationOptions& o,
                                    const HistorySink& history) {
  VIDA_RETURN_IF_ERROR(Validate(o));
  if (record.accel.size() < 2 || !(record.dt > 0))
    return Error{"record: needs dt > 0 and 2+ samples"};
  SimulationReport rep;
  rep.t1 = s.t1();
  rep.period = in.period.value_or(rep.t1);
  if (!(rep.period > 0)) return Error{"period: must be > 0 (s)"};
  const double sa = motion::PseudoSpectralAcceleration(record, rep.period);
  rep.sa_record_g = sa / motion::kStandardGravity;
  if (in.sa_g) {
    if (!(*in.sa_g > 0)) return Error{"sa: must be > 0 (g)"};
    if (!(sa > 0))
      return Error{"record: zero spectral acceleration at T = " + std::to_string(rep.period)};
    rep.scale_factor = *in.sa_g / rep.sa_record_g;
  } else {
    if (!(std::isfinite(in.scale) && in.scale > 0)) return Error{"scale: must be > 0"};
    rep.scale_factor = in.scale;
  }
  rep.sa_target_g = rep.sa_record_g * rep.scale_factor;
  const auto integrator = MakeIntegrator(s, o.integrator);
  rep.result = integrator->Run(motion::Scaled(record, rep.scale_factor), o, history);
  return rep;
}

}  // namespace vida::dynamics
