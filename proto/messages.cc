#include "proto/messages.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <tuple>
#include <type_traits>

#include "engine/common/format.h"
#include "proto/peer_text.h"

namespace vida::proto {

namespace {

// A few of a peer's bytes fit for an error message.
std::string Shown(const std::string& s, size_t max = 48) { return Printable(Truncated(s, max)); }

constexpr Type kAll[] = {Type::kHello,         Type::kWelcome,       Type::kRefuse, Type::kCredit,
                         Type::kJob,           Type::kRecordRequest, Type::kRecord, Type::kResult,
                         Type::kFailure,       Type::kHeartbeat,     Type::kDrain,  Type::kBye,
                         Type::kStatusRequest, Type::kStatus};

// Fields every message of a type must carry, their JSON kinds, and for the names and ids a peer
// sends, the longest string they may be (peer_text.h; 0: no bound here).
struct Field {
  const char* name;
  nlohmann::json::value_t kind;
  size_t max_bytes = 0;
};
using V = nlohmann::json::value_t;

std::vector<Field> Required(Type t) {
  switch (t) {
    case Type::kHello:
      return {{"worker", V::string, kMaxNameBytes},
              {"host", V::string, kMaxNameBytes},
              {"pid", V::number_unsigned},
              {"threads", V::number_unsigned}};
    case Type::kWelcome:
      return {{"campaign", V::string},
              {"heartbeat_s", V::number_float},
              {"liveness", V::number_unsigned},
              {"prefetch_per_thread", V::number_unsigned},
              {"model", V::object},
              {"integrator", V::object}};
    case Type::kRefuse:
      return {{"reason", V::string}};
    case Type::kCredit:
      return {{"credit", V::number_unsigned}};
    case Type::kJob:
      return {{"jobs", V::array}};
    case Type::kRecordRequest:
      return {{"hash", V::string, kMaxNameBytes}};
    case Type::kRecord:
      return {{"hash", V::string, kMaxNameBytes}, {"dt", V::number_float}, {"name", V::string}};
    case Type::kResult:
      return {{"results", V::array}, {"credit", V::number_unsigned}};
    case Type::kFailure:
      return {{"job", V::string, kMaxNameBytes},
              {"retryable", V::boolean},
              {"message", V::string},
              {"credit", V::number_unsigned}};
    case Type::kHeartbeat:
      return {};
    case Type::kDrain:
      return {{"returned", V::array}};
    case Type::kBye:
      return {{"reason", V::string}};
    case Type::kStatusRequest:
      return {};
    case Type::kStatus:
      return {{"status", V::object}};
  }
  return {};
}

// The largest body of a type worth parsing (bytes): a peer's HELLO of megabytes is refused before
// it costs the loop the parse. Names and ids are bounded (kMaxNameBytes), texts cut (kMaxTextBytes)
// after it; the bodies of batches and records only by the message's bound.
size_t MaxBodyBytes(Type t) {
  switch (t) {
    case Type::kHello:
    case Type::kCredit:
    case Type::kRecordRequest:
    case Type::kStatusRequest:
      return 4u << 10;
    case Type::kRefuse:
    case Type::kFailure:
    case Type::kBye:
      return 64u << 10;
    default:
      return kMaxMessageBytes;
  }
}

bool KindMatches(const nlohmann::json& v, V want) {
  if (want == V::number_float) return v.is_number();
  if (want == V::number_unsigned) return v.is_number_integer() && v.get<long long>() >= 0;
  return v.type() == want;
}

// Why `v`, the value of output `name` of result `r`, lies outside `range`, or "" (PHYSICS.md,
// sections 4-5). `harmonic`: the result of a harmonic job.
std::string OutOfRange(const char* name, dynamics::Range range, double v, const Result& r,
                       bool harmonic) {
  using dynamics::Range;
  // Made only for a value out of range: a result's checks allocate nothing.
  const auto what = [name] { return "result: '" + std::string(name) + "'"; };
  if (range == Range::kCount) {
    // The phrase the attack tests and the operators' greps know.
    if (v < 0) return "result: negative impact or contact count '" + std::string(name) + "'";
    if (v > kMaxCount)
      return what() + " is an impact or contact count beyond " + std::to_string(kMaxCount);
    return "";
  }
  if (range == Range::kInputEnergy) {
    if (v < -(kEnergyRoundOff * r.e_tot + 1e-9)) return what() + " is negative beyond round-off";
  } else if (range != Range::kResidual && v < 0) {
    return what() + " is negative";
  }
  switch (range) {
    case Range::kInputEnergy:
    case Range::kEnergy:
      if (std::abs(v) > kMaxEnergyJ)
        return what() + " is an energy beyond " + Num(kMaxEnergyJ) + " J";
      break;
    case Range::kFraction:
      if (v > 1 + 1e-12) return what() + " is outside [0, 1]";
      break;
    case Range::kDisplacement:
      if (v > kMaxDispM) return what() + " is beyond " + Num(kMaxDispM) + " m";
      break;
    case Range::kResidual:
      if (std::abs(v) > kMaxBalanceResidual)
        return what() + " is beyond " + Num(kMaxBalanceResidual) + " in size";
      break;
    case Range::kDuration:
      if (v > kMaxDurationS) return what() + " is beyond " + Num(kMaxDurationS) + " s";
      break;
    case Range::kHeldTime:
      if (!harmonic && v > 2 * kMaxDurationS)
        return what() + " is beyond the record and its free decay (" + Num(2 * kMaxDurationS) +
               " s)";
      break;
    case Range::kSpeed:
      if (v > kMaxSpeedMs) return what() + " is a speed beyond " + Num(kMaxSpeedMs) + " m/s";
      break;
    case Range::kImpulse:
      if (v > kMaxImpulseNs) return what() + " is an impulse beyond " + Num(kMaxImpulseNs) + " N s";
      break;
    case Range::kStress:
      if (v > kMaxStressPa) return what() + " is a stress beyond " + Num(kMaxStressPa) + " Pa";
      break;
    case Range::kForce:
      if (v > kMaxForceN) return what() + " is a force beyond " + Num(kMaxForceN) + " N";
      break;
    case Range::kCount:
      break;
  }
  return "";
}

// Every value of a result in its physical range; a peer's numbers outside it are a bad result,
// never stored.
Status CheckRanges(const Result& r, bool harmonic) {
  std::string bad;
  dynamics::ForEachOutput([&](const auto& f) {
    if (bad.empty())
      bad = OutOfRange(f.name, f.range, static_cast<double>(r.*f.member), r, harmonic);
  });
  if (!bad.empty()) return Error{bad};
  if (r.n_imp > r.n_imp_all) return Error{"result: 'n_imp' counts more rebounds than 'n_imp_all'"};
  if (r.cpu_s < 0) return Error{"result: 'cpu_s' is negative"};
  return Status::Ok();
}

}  // namespace

const char* Name(Type t) {
  switch (t) {
    case Type::kHello:
      return "HELLO";
    case Type::kWelcome:
      return "WELCOME";
    case Type::kRefuse:
      return "REFUSE";
    case Type::kCredit:
      return "CREDIT";
    case Type::kJob:
      return "JOB";
    case Type::kRecordRequest:
      return "RECORD_REQUEST";
    case Type::kRecord:
      return "RECORD";
    case Type::kResult:
      return "RESULT";
    case Type::kFailure:
      return "FAILURE";
    case Type::kHeartbeat:
      return "HEARTBEAT";
    case Type::kDrain:
      return "DRAIN";
    case Type::kBye:
      return "BYE";
    case Type::kStatusRequest:
      return "STATUS_REQUEST";
    case Type::kStatus:
      return "STATUS";
  }
  return "?";
}

const char* ByeText(ByeReason reason) {
  switch (reason) {
    case ByeReason::kCampaignComplete:
      return "campaign complete";
    case ByeReason::kUnknownSession:
      return "unknown session: say HELLO again";
    case ByeReason::kMalformed:
      return "too many malformed messages";
    case ByeReason::kDrained:
      return "drained";
    case ByeReason::kOther:
      return "";
  }
  return "";
}

Bye MakeBye(ByeReason reason) { return Bye{reason, ByeText(reason)}; }

Type TypeOf(const Message& m) { return static_cast<Type>(m.index()); }

namespace {

// The body of each message as JSON (nlohmann orders keys, so the bytes depend on the values
// only). Integers stay integers and reals reals: 1 and 1.0 are different bytes.
struct BodyOf {
  nlohmann::json operator()(const Hello& m) const {
    return {{"worker", m.worker}, {"host", m.host}, {"pid", m.pid}, {"threads", m.threads}};
  }
  nlohmann::json operator()(const Welcome& m) const {
    nlohmann::json o = {{"campaign", m.campaign}, {"heartbeat_s", m.heartbeat_s},
                        {"liveness", m.liveness}, {"prefetch_per_thread", m.prefetch_per_thread},
                        {"model", m.model},       {"integrator", m.integrator}};
    if (m.job_timeout_s) o["job_timeout_s"] = *m.job_timeout_s;
    return o;
  }
  nlohmann::json operator()(const Refuse& m) const { return {{"reason", m.reason}}; }
  nlohmann::json operator()(const Credit& m) const { return {{"credit", m.credit}}; }
  nlohmann::json operator()(const Jobs& m) const {
    nlohmann::json jobs = nlohmann::json::array();
    for (const Job& j : m.jobs) jobs.push_back(ToJson(j));
    return {{"jobs", std::move(jobs)}};
  }
  nlohmann::json operator()(const RecordRequest& m) const { return {{"hash", m.hash}}; }
  nlohmann::json operator()(const Record& m) const {
    return {{"hash", m.hash}, {"dt", m.dt}, {"name", m.name}};
  }
  // Version 3: a result is a row of values in the order of "fields" (one name list per
  // message, not 30 keys per result); a harmonic result, rare and larger, stays an object.
  nlohmann::json operator()(const Results& m) const {
    nlohmann::json results = nlohmann::json::array();
    bool rows = false;
    for (const Result& r : m.results) {
      if (r.harmonic) {
        results.push_back(ToJson(r));
        continue;
      }
      nlohmann::json row = nlohmann::json::array();
      row.get_ref<nlohmann::json::array_t&>().reserve(2 + dynamics::kOutputCount);
      row.push_back(r.job);
      row.push_back(r.cpu_s);
      dynamics::ForEachOutput([&](const auto& f) { row.push_back(r.*f.member); });
      results.push_back(std::move(row));
      rows = true;
    }
    nlohmann::json o = {{"results", std::move(results)}, {"credit", m.credit}};
    if (rows) o["fields"] = ResultFields();
    return o;
  }
  nlohmann::json operator()(const Failure& m) const {
    return {{"job", m.job},
            {"retryable", m.kind == FailureKind::kRetryable},
            {"message", m.message},
            {"credit", m.credit}};
  }
  nlohmann::json operator()(const Heartbeat& m) const {
    nlohmann::json o = nlohmann::json::object();
    if (m.held) o["held"] = *m.held;
    if (m.running) o["running"] = *m.running;
    return o;
  }
  nlohmann::json operator()(const Drain& m) const { return {{"returned", m.returned}}; }
  nlohmann::json operator()(const Bye& m) const {
    return {{"reason", m.reason == ByeReason::kOther ? m.text : ByeText(m.reason)}};
  }
  nlohmann::json operator()(const StatusRequest&) const { return nlohmann::json::object(); }
  nlohmann::json operator()(const StatusReply& m) const { return {{"status", m.status}}; }
};

// The job ids of a JSON array; other elements, and strings too long to be an id, are skipped (a
// peer's junk is not an error here).
std::vector<std::string> Strings(const nlohmann::json& a) {
  std::vector<std::string> out;
  if (!a.is_array()) return out;
  out.reserve(a.size());
  for (const auto& v : a)
    if (v.is_string() && v.get_ref<const std::string&>().size() <= kMaxNameBytes)
      out.push_back(v.get<std::string>());
  return out;
}

// A result's job id, if `v` is one.
bool JobId(const nlohmann::json& v) {
  return v.is_string() && v.get_ref<const std::string&>().size() <= kMaxNameBytes;
}

std::optional<std::vector<std::string>> OptionalStrings(const nlohmann::json& body,
                                                        const char* key) {
  const auto it = body.find(key);
  if (it == body.end() || !it->is_array()) return std::nullopt;
  return Strings(*it);
}

// Where each value of a result row is: the column of "job", "cpu_s" and of each output (in
// ForEachOutput order) in the message's "fields"; -1: not there.
struct RowLayout {
  int job = -1, cpu_s = -1;
  size_t width = 0;
  std::vector<int> outputs;
};

RowLayout Layout(const nlohmann::json& body) {
  RowLayout l;
  l.outputs.assign(dynamics::kOutputCount, -1);
  const auto f = body.find("fields");
  if (f == body.end() || !f->is_array()) return l;
  l.width = f->size();
  for (size_t c = 0; c < f->size(); ++c) {
    if (!(*f)[c].is_string()) continue;
    const std::string& name = (*f)[c].get_ref<const std::string&>();
    if (name == "job") l.job = static_cast<int>(c);
    if (name == "cpu_s") l.cpu_s = static_cast<int>(c);
    int k = 0;
    dynamics::ForEachOutput([&](const auto& out) {
      if (name == out.name) l.outputs[k] = static_cast<int>(c);
      ++k;
    });
  }
  return l;
}

// Reads `v`, the value of `key`, into `*out`: an integer for a count, a finite number for a real.
template <typename T>
Status ReadValue(const nlohmann::json& v, const char* key, T* out) {
  if (!(std::is_integral_v<T> ? v.is_number_integer() : v.is_number()))
    return Error{std::string("result: missing or malformed '") + key + "'"};
  *out = v.get<T>();
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(*out)) return Error{std::string("result: '") + key + "' is not finite"};
  return Status::Ok();
}

// A result row of a version-3 RESULT (the values in the order of its "fields"), checked as
// ResultFromJson checks an object.
Expected<Result> ResultFromRow(const nlohmann::json& row, const RowLayout& l) {
  if (l.width == 0) return Error{"result: a row of values without the message's 'fields'"};
  if (row.size() != l.width)
    return Error{"result: a row of " + std::to_string(row.size()) + " values, 'fields' names " +
                 std::to_string(l.width)};
  if (l.job < 0 || !row[l.job].is_string()) return Error{"result: missing job id"};
  if (!JobId(row[l.job]))
    return Error{"result: job id longer than " + std::to_string(kMaxNameBytes) + " bytes"};
  Result r;
  r.job = row[l.job].get<std::string>();
  std::string bad;
  int k = 0;
  dynamics::ForEachOutput([&](const auto& f) {
    const int c = l.outputs[k++];
    if (!bad.empty()) return;
    if (c < 0) {
      bad = std::string("result: missing or malformed '") + f.name + "'";
      return;
    }
    if (auto read = ReadValue(row[c], f.name, &(r.*f.member)); !read) bad = read.error();
  });
  if (!bad.empty()) return Error{bad};
  if (l.cpu_s < 0) return Error{"result: missing or malformed 'cpu_s'"};
  VIDA_RETURN_IF_ERROR(ReadValue(row[l.cpu_s], "cpu_s", &r.cpu_s));
  VIDA_RETURN_IF_ERROR(CheckRanges(r, false));
  return r;
}

// The typed message of a body already checked against Required(type).
Message FromBody(Type type, const nlohmann::json& b, std::vector<double> samples) {
  switch (type) {
    case Type::kHello:
      return Hello{b["worker"].get<std::string>(), b["host"].get<std::string>(),
                   b["pid"].get<long>(), b["threads"].get<long>()};
    case Type::kWelcome: {
      Welcome w;
      w.campaign = b["campaign"].get<std::string>();
      w.heartbeat_s = b["heartbeat_s"].get<double>();
      w.liveness = b["liveness"].get<long>();
      w.prefetch_per_thread = b["prefetch_per_thread"].get<long>();
      if (const auto it = b.find("job_timeout_s"); it != b.end() && it->is_number())
        w.job_timeout_s = it->get<double>();
      w.model = b["model"];
      w.integrator = b["integrator"];
      return w;
    }
    case Type::kRefuse:
      return Refuse{Truncated(b["reason"].get_ref<const std::string&>(), kMaxTextBytes)};
    case Type::kCredit:
      return Credit{b["credit"].get<long>()};
    case Type::kJob: {
      Jobs m;
      for (const auto& jj : b["jobs"]) {
        auto j = JobFromJson(jj);
        if (j) {
          m.jobs.push_back(std::move(j).value());
          continue;
        }
        const auto id = jj.is_object() ? jj.find("id") : jj.end();
        m.bad.push_back(
            {id != jj.end() && id->is_string() ? id->get<std::string>() : "", j.error()});
      }
      return m;
    }
    case Type::kRecordRequest:
      return RecordRequest{b["hash"].get<std::string>()};
    case Type::kRecord:
      return Record{b["hash"].get<std::string>(), b["dt"].get<double>(),
                    b["name"].get<std::string>(), std::move(samples)};
    case Type::kResult: {
      Results m;
      m.credit = b["credit"].get<long>();
      const RowLayout layout = Layout(b);
      size_t position = 0;
      for (const auto& jr : b["results"]) {
        auto r = jr.is_array() ? ResultFromRow(jr, layout) : ResultFromJson(jr);
        if (r) {
          m.results.push_back(std::move(r).value());
        } else {
          std::string job;
          if (jr.is_object() && jr.contains("job") && JobId(jr["job"]))
            job = jr["job"].get<std::string>();
          if (jr.is_array() && layout.job >= 0 && static_cast<size_t>(layout.job) < jr.size() &&
              JobId(jr[layout.job]))
            job = jr[layout.job].get<std::string>();
          m.bad.push_back({position, job, r.error()});
        }
        ++position;
      }
      return m;
    }
    case Type::kFailure:
      return Failure{b["job"].get<std::string>(),
                     b["retryable"].get<bool>() ? FailureKind::kRetryable : FailureKind::kPermanent,
                     Truncated(b["message"].get_ref<const std::string&>(), kMaxTextBytes),
                     b["credit"].get<long>()};
    case Type::kHeartbeat:
      return Heartbeat{OptionalStrings(b, "held"), OptionalStrings(b, "running")};
    case Type::kDrain:
      return Drain{Strings(b["returned"])};
    case Type::kBye: {
      Bye m;
      m.text = Truncated(b["reason"].get_ref<const std::string&>(), kMaxTextBytes);
      for (ByeReason r : {ByeReason::kCampaignComplete, ByeReason::kUnknownSession,
                          ByeReason::kMalformed, ByeReason::kDrained})
        if (m.text == ByeText(r)) m.reason = r;
      return m;
    }
    case Type::kStatusRequest:
      return StatusRequest{};
    case Type::kStatus:
      return StatusReply{b["status"]};
  }
  return Heartbeat{};
}

Error Malformed(std::string message) {
  return Error{std::move(message), ErrorCode::kMalformedMessage};
}

}  // namespace

std::optional<int> HeaderVersion(const std::vector<std::string>& frames) {
  if (frames.empty()) return std::nullopt;
  const std::string& h = frames[0];
  const std::string prefix = std::string(kProtocol) + "/";
  if (h.rfind(prefix, 0) != 0) return std::nullopt;
  const auto space = h.find(' ');
  const std::string v = h.substr(
      prefix.size(), space == std::string::npos ? std::string::npos : space - prefix.size());
  if (v.empty() || v.size() > 4 || v.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  return std::stoi(v);
}

std::string JobsBody(const Jobs& m) {
  std::string out = "{\"jobs\":[";
  for (size_t i = 0; i < m.jobs.size(); ++i) {
    const Job& j = m.jobs[i];
    if (i > 0) out += ',';
    if (j.harmonic) {
      out += ToJson(j).dump();
      continue;
    }
    // ToJson(j)'s keys, inserted in the order nlohmann's std::map keeps them (sorted).
    nlohmann::ordered_json o = nlohmann::ordered_json::object();
    o.get_ref<nlohmann::ordered_json::object_t&>().reserve(10);
    o["cor"] = j.cor;
    o["gap"] = j.gap;
    o["id"] = j.id;
    o["kind"] = j.kind;
    if (!j.record.empty()) o["record"] = j.record;
    o["sa"] = j.sa;
    o["scale"] = j.scale;
    if (j.work_s > 0) o["work_s"] = j.work_s;
    out += o.dump();
  }
  return out + "]}";
}

std::vector<std::string> Encode(const Message& m, int version) {
  const Type type = TypeOf(m);
  std::vector<std::string> f;
  f.push_back(std::string(kProtocol) + "/" + std::to_string(version) + " " + Name(type));
  const auto* jobs = std::get_if<Jobs>(&m);
  f.push_back(jobs ? JobsBody(*jobs) : std::visit(BodyOf{}, m).dump());
  if (const auto* rec = std::get_if<Record>(&m)) {
    std::string raw(rec->samples.size() * sizeof(double), '\0');
    if (!rec->samples.empty()) std::memcpy(raw.data(), rec->samples.data(), raw.size());
    f.push_back(std::move(raw));
  }
  return f;
}

Expected<Message> Decode(const std::vector<std::string>& frames) {
  if (frames.size() < 2)
    return Malformed("message has " + std::to_string(frames.size()) + " frames, needs 2");
  size_t total = 0;
  for (const auto& fr : frames) total += fr.size();
  if (total > kMaxMessageBytes)
    return Malformed("message of " + std::to_string(total) + " bytes is too large");
  const std::string& h = frames[0];
  const std::string prefix = std::string(kProtocol) + "/";
  if (h.rfind(prefix, 0) != 0) return Malformed("not a vida message (header '" + Shown(h) + "')");
  const auto space = h.find(' ');
  if (space == std::string::npos) return Malformed("header without a message type");
  const std::string version = h.substr(prefix.size(), space - prefix.size());
  if (version != std::to_string(kVersion))
    return Error{"protocol version " + Shown(version, 32) + " is not supported (this is version " +
                     std::to_string(kVersion) + ")",
                 ErrorCode::kProtocolVersion};
  const std::string name = h.substr(space + 1);
  Type type = Type::kHeartbeat;
  bool known = false;
  for (Type t : kAll)
    if (name == Name(t)) {
      type = t;
      known = true;
    }
  if (!known) return Malformed("unknown message type '" + Shown(name) + "'");
  const size_t want_frames = type == Type::kRecord ? 3 : 2;
  if (frames.size() != want_frames)
    return Malformed(std::string(Name(type)) + " needs " + std::to_string(want_frames) +
                     " frames, got " + std::to_string(frames.size()));
  if (frames[1].size() > MaxBodyBytes(type))
    return Malformed(std::string(Name(type)) + ": a body of " + std::to_string(frames[1].size()) +
                     " bytes (at most " + std::to_string(MaxBodyBytes(type)) + ")");
  const nlohmann::json body = nlohmann::json::parse(frames[1], nullptr, /*allow_exceptions=*/false);
  if (body.is_discarded() || !body.is_object())
    return Malformed(std::string(Name(type)) + ": body is not a JSON object");
  for (const Field& f : Required(type)) {
    const auto it = body.find(f.name);
    if (it == body.end())
      return Malformed(std::string(Name(type)) + ": missing field '" + f.name + "'");
    if (!KindMatches(*it, f.kind))
      return Malformed(std::string(Name(type)) + ": field '" + f.name + "' has the wrong type");
    if (f.max_bytes > 0 && it->get_ref<const std::string&>().size() > f.max_bytes)
      return Malformed(std::string(Name(type)) + ": field '" + f.name + "' is longer than " +
                       std::to_string(f.max_bytes) + " bytes (" +
                       std::to_string(it->get_ref<const std::string&>().size()) + ")");
  }
  std::vector<double> samples;
  if (type == Type::kRecord) {
    if (frames[2].size() % sizeof(double) != 0)
      return Malformed("RECORD: samples frame is not float64");
    samples.resize(frames[2].size() / sizeof(double));
    if (!samples.empty()) std::memcpy(samples.data(), frames[2].data(), frames[2].size());
  }
  return FromBody(type, body, std::move(samples));
}

nlohmann::json ToJson(const Job& j) {
  nlohmann::json o = {{"id", j.id},   {"kind", j.kind}, {"gap", j.gap},
                      {"cor", j.cor}, {"sa", j.sa},     {"scale", j.scale}};
  if (!j.record.empty()) o["record"] = j.record;
  if (j.work_s > 0) o["work_s"] = j.work_s;
  if (j.harmonic) {
    o["harmonic"] = {{"amplitude", j.harmonic->amplitude},
                     {"frequency", j.harmonic->frequency},
                     {"samples_per_period", j.harmonic->samples_per_period},
                     {"transient_periods", j.harmonic->transient_periods},
                     {"kept_periods", j.harmonic->kept_periods}};
  }
  return o;
}

Expected<Job> JobFromJson(const nlohmann::json& o) {
  if (!o.is_object()) return Error{"job is not an object"};
  Job j;
  auto str = [&](const char* k, std::string& out, bool required) -> bool {
    const auto it = o.find(k);
    if (it == o.end()) return !required;
    if (!it->is_string()) return false;
    out = it->get<std::string>();
    return true;
  };
  auto num = [&](const char* k, double& out, bool required) -> bool {
    const auto it = o.find(k);
    if (it == o.end()) return !required;
    if (!it->is_number()) return false;
    out = it->get<double>();
    return std::isfinite(out);
  };
  if (!str("id", j.id, true) || !str("kind", j.kind, true) || !str("record", j.record, false))
    return Error{"job: missing or malformed field"};
  // JSON has no infinity: a non-finite number arrives as null, and is named here.
  for (auto [key, out, required] : {std::tuple{"gap", &j.gap, true},
                                    {"cor", &j.cor, true},
                                    {"sa", &j.sa, true},
                                    {"scale", &j.scale, true},
                                    {"work_s", &j.work_s, false}})
    if (!num(key, *out, required))
      return Error{std::string("job: ") + key + " is missing or not a finite number"};
  if (j.kind != "simulation" && j.kind != "harmonic" && j.kind != "benchmark")
    return Error{"job: unknown kind '" + j.kind + "'"};
  if (j.kind == "simulation" && j.record.empty()) return Error{"job: simulation without a record"};
  if (j.kind == "harmonic") {
    const auto h = o.find("harmonic");
    if (h == o.end() || !h->is_object()) return Error{"job: harmonic without its excitation"};
    HarmonicSpec s;
    auto real = [&](const char* k, double& out) {
      const auto it = h->find(k);
      if (it == h->end() || !it->is_number()) return false;
      out = it->get<double>();
      return std::isfinite(out);
    };
    auto integer = [&](const char* k, int& out, int lo) {
      const auto it = h->find(k);
      if (it == h->end() || !it->is_number_integer()) return false;
      const long v = it->get<long>();
      if (v < lo || v > 100000000) return false;
      out = static_cast<int>(v);
      return true;
    };
    if (!real("amplitude", s.amplitude) || !real("frequency", s.frequency) || !(s.frequency > 0) ||
        s.amplitude < 0 || !integer("samples_per_period", s.samples_per_period, 8) ||
        !integer("transient_periods", s.transient_periods, 0) ||
        !integer("kept_periods", s.kept_periods, 1))
      return Error{"job: malformed harmonic excitation"};
    j.harmonic = s;
  }
  return j;
}

nlohmann::json ResultFields() {
  nlohmann::json f = {"job", "cpu_s"};
  dynamics::ForEachOutput([&](const auto& out) { f.push_back(out.name); });
  return f;
}

Status CheckResult(const Result& r) {
  // JSON has no NaN or infinity (they would arrive as null): named here, as ResultFromJson would.
  std::string bad;
  dynamics::ForEachOutput([&](const auto& f) {
    if constexpr (std::is_floating_point_v<typename std::decay_t<decltype(f)>::Type>)
      if (bad.empty() && !std::isfinite(r.*f.member))
        bad = std::string("result: '") + f.name + "' is not finite";
  });
  if (bad.empty() && !std::isfinite(r.cpu_s)) bad = "result: 'cpu_s' is not finite";
  if (r.harmonic)
    for (double v : r.harmonic->poincare)
      if (bad.empty() && !std::isfinite(v))
        bad = "result: 'poincare' holds a value that is not a finite number";
  if (!bad.empty()) return Error{bad};
  return CheckRanges(r, r.harmonic.has_value());
}

nlohmann::json ToJson(const Result& r) {
  nlohmann::json o = {{"job", r.job}, {"cpu_s", r.cpu_s}};
  dynamics::ForEachOutput([&](const auto& f) { o[f.name] = r.*f.member; });
  if (r.harmonic) {
    o["harmonic"] = {{"orbit_period", r.harmonic->orbit_period},
                     {"n_imp_kept", r.harmonic->n_imp_kept},
                     {"poincare", r.harmonic->poincare}};
  }
  return o;
}

namespace {

// Reads `key` of `o` into `*out`: an integer for a count, a finite number for a real.
template <typename T>
Status ReadNumber(const nlohmann::json& o, const char* key, T* out) {
  const auto it = o.find(key);
  const bool kind_ok =
      it != o.end() && (std::is_integral_v<T> ? it->is_number_integer() : it->is_number());
  if (!kind_ok) return Error{std::string("result: missing or malformed '") + key + "'"};
  *out = it->get<T>();
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(*out)) return Error{std::string("result: '") + key + "' is not finite"};
  return Status::Ok();
}

}  // namespace

Expected<Result> ResultFromJson(const nlohmann::json& o) {
  if (!o.is_object()) return Error{"result is not an object"};
  Result r;
  const auto job = o.find("job");
  if (job == o.end() || !job->is_string()) return Error{"result: missing job id"};
  if (!JobId(*job))
    return Error{"result: job id longer than " + std::to_string(kMaxNameBytes) + " bytes"};
  r.job = job->get<std::string>();
  std::string bad;
  dynamics::ForEachOutput([&](const auto& f) {
    if (!bad.empty()) return;
    if (auto read = ReadNumber(o, f.name, &(r.*f.member)); !read) bad = read.error();
  });
  if (!bad.empty()) return Error{bad};
  VIDA_RETURN_IF_ERROR(ReadNumber(o, "cpu_s", &r.cpu_s));
  VIDA_RETURN_IF_ERROR(CheckRanges(r, o.contains("harmonic")));
  if (const auto h = o.find("harmonic"); h != o.end()) {
    if (!h->is_object()) return Error{"result: 'harmonic' is not an object"};
    Result::Harmonic out;
    const auto period = h->find("orbit_period"), kept = h->find("n_imp_kept"),
               pc = h->find("poincare");
    if (period == h->end() || !period->is_number_integer() || kept == h->end() ||
        !kept->is_number_integer() || pc == h->end() || !pc->is_array() || pc->size() % 2 != 0)
      return Error{"result: malformed 'harmonic'"};
    out.orbit_period = period->get<int>();
    out.n_imp_kept = kept->get<long>();
    if (out.orbit_period < 0 || out.n_imp_kept < 0)
      return Error{"result: negative count in 'harmonic'"};
    out.poincare.reserve(pc->size());
    for (const auto& v : *pc) {
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        return Error{"result: 'poincare' holds a value that is not a finite number"};
      out.poincare.push_back(v.get<double>());
    }
    r.harmonic = std::move(out);
  }
  return r;
}

}  // namespace vida::proto
