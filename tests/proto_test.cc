#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/testing/test_models.h"
#include "proto/hash.h"
#include "proto/messages.h"
#include "proto/model_json.h"

namespace vida::proto {
namespace {

namespace fs = std::filesystem;

TEST(Proto, EveryTypeRoundTrips) {
  Job j;
  j.id = "abc";
  j.record = "deadbeef";
  j.gap = 0.064;
  j.cor = 0.49;
  j.sa = 1.3;
  j.scale = 2.5;
  Result r;
  r.job = "abc";
  r.n_imp = 12;
  r.n_imp_all = 15;
  r.e_in = 1.5;
  r.o1 = 0.25;
  Heartbeat hb;
  hb.running = std::vector<std::string>{"abc"};
  const std::vector<Message> msgs = {
      Hello{"w", "h", 12, 4},
      Welcome{"c", 0.5, 3, 600.0, 2, {{"pipe", {{"span", 12.0}}}}, {{"integrator", "exact"}}},
      Refuse{"threads must be in 1..4096"},
      Credit{8},
      Jobs{{j}, {}},
      RecordRequest{"x"},
      Record{"x", 0.005, "r", {1.0, -2.5, 3.25}},
      Results{{r}, {}, 1},
      Failure{"abc", FailureKind::kRetryable, "m", 1},
      hb,
      Heartbeat{},
      Drain{{"abc"}},
      MakeBye(ByeReason::kCampaignComplete),
      Bye{ByeReason::kOther, "something else"},
      StatusRequest{},
      StatusReply{{{"campaign", "c"}, {"jobs", {{"total", 3}}}}},
  };
  for (const Message& m : msgs) {
    const auto frames = Encode(m);
    auto d = Decode(frames);
    ASSERT_TRUE(d) << frames[0] << ": " << d.error();
    EXPECT_EQ(TypeOf(*d), TypeOf(m));
    EXPECT_EQ(Encode(*d), frames) << frames[0];
  }
  const auto rec = std::get<Record>(Decode(Encode(msgs[6])).value());
  EXPECT_EQ(rec.samples, (std::vector<double>{1.0, -2.5, 3.25}));
  EXPECT_EQ(std::get<Failure>(Decode(Encode(msgs[8])).value()).kind, FailureKind::kRetryable);
  EXPECT_FALSE(std::get<Heartbeat>(Decode(Encode(Heartbeat{})).value()).held);
  EXPECT_EQ(std::get<Bye>(Decode(Encode(msgs[13])).value()).text, "something else");
  auto jj = JobFromJson(ToJson(j));
  ASSERT_TRUE(jj);
  EXPECT_EQ(jj->record, "deadbeef");
  EXPECT_EQ(jj->scale, 2.5);
  auto rr = ResultFromJson(ToJson(r));
  ASSERT_TRUE(rr);
  EXPECT_EQ(rr->n_imp, 12);
}

TEST(Proto, RefusesMalformedMessages) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{"vida/4 HELLO"}, "frames"},
      {{"http/1 GET", "{}"}, "not a vida message"},
      {{"vida/2 HELLO", "{}"}, "protocol version 2 is not supported"},
      {{"vida/4 NONSENSE", "{}"}, "unknown message type"},
      {{"vida/4 CREDIT", "{\"credit\": "}, "not a JSON object"},
      {{"vida/4 CREDIT", "[1, 2]"}, "not a JSON object"},
      {{"vida/4 CREDIT", "{}"}, "missing field 'credit'"},
      {{"vida/4 CREDIT", "{\"credit\": -3}"}, "wrong type"},
      {{"vida/4 RECORD", "{\"hash\": \"x\", \"dt\": 0.1, \"name\": \"n\"}", "abc"}, "not float64"},
      {{"vida/4 RECORD", "{\"hash\": \"x\", \"dt\": 0.1, \"name\": \"n\"}"}, "needs 3 frames"},
  };
  for (const auto& [frames, expect] : bad) {
    auto d = Decode(frames);
    ASSERT_FALSE(d) << frames[0];
    EXPECT_NE(d.error().find(expect), std::string::npos) << d.error();
    // Only a version mismatch is answered with REFUSE: callers tell it by its code.
    EXPECT_EQ(d.code() == ErrorCode::kProtocolVersion, frames[0] == "vida/2 HELLO") << d.error();
    if (d.code() != ErrorCode::kProtocolVersion) {
      EXPECT_EQ(d.code(), ErrorCode::kMalformedMessage);
    }
  }
  Result plain;
  plain.job = "j";
  nlohmann::json r = ToJson(plain);
  r["o1"] = std::nan("");
  EXPECT_FALSE(ResultFromJson(r));  // not finite: a failed attempt, never stored
  r = ToJson(plain);
  r.erase("e_in");
  EXPECT_FALSE(ResultFromJson(r));
}

// A result's numbers must lie in their physical range (PHYSICS.md 4-5): a forged or corrupt
// value is a bad result, never stored.
TEST(Proto, RefusesResultValuesOutsideTheirRange) {
  Result honest;
  honest.job = "j";
  honest.n_imp = 948;
  honest.n_imp_all = 1003;
  honest.e_in = 22399.5;
  honest.e_dam = 22302.7;
  honest.e_imp = 96.72;
  honest.e_tot = 22399.42;
  honest.o1 = 1.0;  // every joule dissipated by impacts: the upper end is allowed
  ASSERT_TRUE(ResultFromJson(ToJson(honest)));
  const std::vector<std::pair<std::string, nlohmann::json>> bad = {
      {"n_imp", -1},
      {"n_contacts", -3},
      {"e_dam", -1e-3},
      {"e_imp", -5.0},
      {"e_tot", -1.0},
      {"e_in", -100.0},
      {"e_in", 1e300},
      {"e_dam", 2e12},
      {"o1", -0.01},
      {"o1", 1.01},
      {"cpu_s", -1.0},
      {"max_abs_disp", -0.1},
      {"contact_time", -1.0},
      {"decay_time", -2.0},
      {"max_abs_disp", 1e300},
      {"max_abs_disp", 1001.0},
      {"energy_balance_residual", 1e299},
      {"energy_balance_residual", -1e4},
      {"n_imp", 9000000000000000000},
      {"n_contacts", 9000000000000000000},
      {"n_imp", 1000000000001},
      {"decay_time", 3601.0},
      {"contact_time", 7201.0},
      {"contact_time", 1e300},
      {"n_imp", 1004},  // more counted rebounds than rebounds
      {"max_impact_speed", 341.0},
      {"impulse_sum", -1.0},
      {"max_bending_stress", 2e13},
      {"max_support_force", -5.0},
      {"n_energy_gain", -1},
      {"e_gain", -1e-3},
  };
  for (const auto& [field, value] : bad) {
    nlohmann::json r = ToJson(honest);
    r[field] = value;
    EXPECT_FALSE(ResultFromJson(r)) << field << " = " << value.dump();
  }
  // Round-off below zero in the input energy of a result that dissipated almost nothing passes.
  Result quiet;
  quiet.job = "q";
  quiet.e_in = -1e-12;
  EXPECT_TRUE(ResultFromJson(ToJson(quiet)));
  // The upper ends themselves are honest: a long chattering record, a diverging Newmark balance.
  Result loud = honest;
  loud.n_imp = loud.n_imp_all = loud.n_contacts = kMaxCount;
  loud.max_abs_disp = kMaxDispM;
  loud.max_impact_speed = kMaxSpeedMs;
  loud.impulse_sum = kMaxImpulseNs;
  loud.max_bending_stress = kMaxStressPa;
  loud.max_support_force = kMaxForceN;
  loud.energy_balance_residual = -kMaxBalanceResidual;
  loud.decay_time = kMaxDurationS;
  loud.contact_time = 2 * kMaxDurationS;
  EXPECT_TRUE(ResultFromJson(ToJson(loud)));
  // A harmonic job's contact time spans its forcing periods, not a record.
  Result slow = honest;
  slow.contact_time = 1e5;
  slow.harmonic = Result::Harmonic{1, 0, {}};
  EXPECT_TRUE(ResultFromJson(ToJson(slow)));
  Result h;
  h.job = "h";
  h.harmonic = Result::Harmonic{-1, 0, {}};
  EXPECT_FALSE(ResultFromJson(ToJson(h)));
}

// The JOBS body made without a std::map per job is, byte for byte, the JSON of ToJson(job)
// for every job (every optional key present and absent, reals that print in each of
// nlohmann's forms, a name to escape, a harmonic job), and decodes to the same jobs.
TEST(Proto, JobsBodyIsTheBytesOfItsJson) {
  Jobs m;
  Job plain;
  plain.id = "0123abcd";
  plain.kind = "simulation";
  plain.record = "rec\"hash\\\u00e9";
  plain.gap = 0.04;
  plain.cor = 1;
  plain.sa = 1e-5;
  plain.scale = 123456789.125;
  m.jobs.push_back(plain);
  Job bench;
  bench.id = "b";
  bench.kind = "benchmark";
  bench.work_s = 0.25;
  bench.sa = -0.0;
  bench.scale = 1.0 / 3.0;
  m.jobs.push_back(bench);
  Job harm = plain;
  harm.kind = "harmonic";
  harm.harmonic = HarmonicSpec{1.5, 4.25, 128, 30, 3};
  m.jobs.push_back(harm);
  nlohmann::json generic = {{"jobs", nlohmann::json::array()}};
  for (const Job& j : m.jobs) generic["jobs"].push_back(ToJson(j));
  EXPECT_EQ(JobsBody(m), generic.dump());
  EXPECT_EQ(JobsBody(Jobs{}), nlohmann::json({{"jobs", nlohmann::json::array()}}).dump());
  auto back = Decode(Encode(m));
  ASSERT_TRUE(back) << back.error();
  const auto& got = std::get<Jobs>(*back);
  ASSERT_EQ(got.jobs.size(), 3u);
  EXPECT_EQ(ToJson(got.jobs[0]), ToJson(plain));
  EXPECT_EQ(ToJson(got.jobs[1]), ToJson(bench));
  EXPECT_EQ(ToJson(got.jobs[2]), ToJson(harm));
}

// A job's keys that Job does not have are ignored, among them "poison" and "fail", which
// schedulers before vida_test_worker sent with benchmark jobs: no job can kill or fail a worker.
TEST(Proto, AJobCarryingTheRetiredTestFlagsDecodesWithoutThem) {
  Job bench;
  bench.id = "b";
  bench.kind = "benchmark";
  bench.work_s = 0.5;
  nlohmann::json old = ToJson(bench);
  old["poison"] = true;
  old["fail"] = 1;
  auto job = JobFromJson(old);
  ASSERT_TRUE(job) << job.error();
  EXPECT_EQ(ToJson(*job), ToJson(bench));
  auto m = Decode({"vida/4 JOB", nlohmann::json({{"jobs", {old}}}).dump()});
  ASSERT_TRUE(m) << m.error();
  const auto& jobs = std::get<Jobs>(*m);
  ASSERT_EQ(jobs.jobs.size(), 1u);
  EXPECT_TRUE(jobs.bad.empty());
  EXPECT_EQ(JobsBody(jobs), nlohmann::json({{"jobs", {ToJson(bench)}}}).dump());
}

TEST(Proto, HarmonicJobAndResultRoundTrip) {
  Job j;
  j.id = "h1";
  j.kind = "harmonic";
  j.gap = 0.02;
  j.cor = 0.6;
  j.harmonic = HarmonicSpec{1.5, 4.25, 128, 50, 20};
  auto back = JobFromJson(ToJson(j));
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_TRUE(back->harmonic.has_value());
  EXPECT_EQ(back->harmonic->frequency, 4.25);
  EXPECT_EQ(back->harmonic->kept_periods, 20);
  nlohmann::json bad = ToJson(j);
  bad["harmonic"]["samples_per_period"] = 2;
  EXPECT_FALSE(JobFromJson(bad));
  bad.erase("harmonic");
  EXPECT_FALSE(JobFromJson(bad));  // a harmonic job must say its excitation

  Result r;
  r.job = "h1";
  r.harmonic = Result::Harmonic{2, 7, {0.01, -0.2, 0.012, 0.3}};
  auto rb = ResultFromJson(ToJson(r));
  ASSERT_TRUE(rb.ok()) << rb.error();
  ASSERT_TRUE(rb->harmonic.has_value());
  EXPECT_EQ(rb->harmonic->orbit_period, 2);
  EXPECT_EQ(rb->harmonic->poincare, r.harmonic->poincare);
  nlohmann::json odd = ToJson(r);
  odd["harmonic"]["poincare"].push_back(1.0);  // an unpaired sample
  EXPECT_FALSE(ResultFromJson(odd));
}

// tests/data/proto/*.msg: recorded messages, one frame per line (the RECORD samples frame as
// hex). Each must decode, and encode back to the same frames.
TEST(Proto, RecordedMessagesDecodeAndReencode) {
  const fs::path dir = fs::path(VIDA_SOURCE_DIR) / "tests/data/proto";
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".msg") continue;
    std::ifstream in(e.path());
    std::vector<std::string> frames;
    std::string line;
    while (std::getline(in, line)) frames.push_back(line);
    if (frames.size() == 3) {  // hex samples
      std::string raw;
      for (size_t i = 0; i + 1 < frames[2].size(); i += 2)
        raw.push_back(static_cast<char>(std::stoi(frames[2].substr(i, 2), nullptr, 16)));
      frames[2] = raw;
    }
    auto m = Decode(frames);
    ASSERT_TRUE(m) << e.path() << ": " << m.error();
    const auto again = Encode(*m);
    ASSERT_EQ(again.size(), frames.size()) << e.path();
    EXPECT_EQ(again[0], frames[0]) << e.path();
    EXPECT_EQ(nlohmann::json::parse(again[1]), nlohmann::json::parse(frames[1])) << e.path();
    if (frames.size() == 3) {
      EXPECT_EQ(again[2], frames[2]);
    }
    ++n;
  }
  EXPECT_GE(n, 10);
}

// The worker's bytes: a recorded version-3 RESULT (rows of values named once by "fields") reads
// into the same result as the recorded object of version 2, key for key and value for value: the
// wire carries every output of result_schema.h either way.
TEST(Proto, RecordedResultEncodesToTheSameBytes) {
  std::ifstream in(fs::path(VIDA_SOURCE_DIR) / "tests/data/proto/result.msg");
  std::string header, body;
  std::getline(in, header);
  std::getline(in, body);
  auto m = Decode({header, body});
  ASSERT_TRUE(m) << m.error();
  const auto& rows = std::get<Results>(*m);
  ASSERT_EQ(rows.results.size(), 1u);
  ASSERT_TRUE(rows.bad.empty());
  EXPECT_EQ(rows.results[0].n_imp, 948);
  EXPECT_EQ(rows.results[0].cpu_s, 0.0092);
  EXPECT_EQ(rows.results[0].n_contact_steps, 42013);
  std::ifstream obj_in(fs::path(VIDA_SOURCE_DIR) / "tests/data/proto/result_object.json");
  const nlohmann::json recorded = nlohmann::json::parse(obj_in);
  EXPECT_EQ(ToJson(rows.results[0]).dump(), recorded.dump());
  auto r = ResultFromJson(recorded);
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(ToJson(*r).dump(), recorded.dump());
}

// Version 3's rows: a value is found by its name in "fields", whatever the order; a row that does
// not match them, or a value out of range, is a bad entry of the batch (with its job id).
TEST(Proto, ResultRowsAreReadByFieldNameAndChecked) {
  Result a;
  a.job = "a";
  a.n_imp = 3;
  a.n_imp_all = 4;
  a.o1 = 0.5;
  const auto frames = Encode(Results{{a}, {}, 1});
  nlohmann::json body = nlohmann::json::parse(frames[1]);
  ASSERT_TRUE(body["results"][0].is_array());
  ASSERT_EQ(body["fields"], ResultFields());
  // The same values with the fields reversed.
  nlohmann::json reversed = body;
  std::reverse(reversed["fields"].begin(), reversed["fields"].end());
  std::reverse(reversed["results"][0].begin(), reversed["results"][0].end());
  auto d = Decode({frames[0], reversed.dump()});
  ASSERT_TRUE(d);
  ASSERT_EQ(std::get<Results>(*d).results.size(), 1u);
  EXPECT_EQ(std::get<Results>(*d).results[0].n_imp, 3);
  EXPECT_EQ(std::get<Results>(*d).results[0].o1, 0.5);
  nlohmann::json bad = body;
  bad["results"].push_back(bad["results"][0]);
  bad["results"][1][0] = "b";
  bad["results"][1].erase(bad["results"][1].size() - 1);  // one value short
  const size_t o1 =
      std::find(body["fields"].begin(), body["fields"].end(), "o1") - body["fields"].begin();
  bad["results"].push_back(bad["results"][0]);
  bad["results"][2][0] = "c";
  bad["results"][2][o1] = 7;  // o1 outside [0, 1]
  d = Decode({frames[0], bad.dump()});
  ASSERT_TRUE(d);
  const auto& r = std::get<Results>(*d);
  ASSERT_EQ(r.results.size(), 1u);
  ASSERT_EQ(r.bad.size(), 2u);
  EXPECT_EQ(r.bad[0].job, "b");
  EXPECT_NE(r.bad[0].error.find("values"), std::string::npos) << r.bad[0].error;
  EXPECT_EQ(r.bad[1].job, "c");
  EXPECT_NE(r.bad[1].error.find("outside [0, 1]"), std::string::npos) << r.bad[1].error;
  nlohmann::json no_fields = body;
  no_fields.erase("fields");
  d = Decode({frames[0], no_fields.dump()});
  ASSERT_TRUE(d);
  EXPECT_EQ(std::get<Results>(*d).bad.size(), 1u);
  // What a worker checks before sending: NaN would travel as null.
  Result nan = a;
  nan.e_in = std::nan("");
  EXPECT_FALSE(CheckResult(nan));
  EXPECT_TRUE(CheckResult(a));
}

// A peer of another version is refused in its own version's header, naming both versions, so
// that a worker of version 2 can read why and exit.
TEST(Proto, AnotherVersionIsRefusedInItsOwnHeader) {
  const std::vector<std::string> old = {"vida/2 HELLO",
                                        R"({"worker":"w","host":"h","pid":1,"threads":1})"};
  auto d = Decode(old);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.code(), ErrorCode::kProtocolVersion);
  EXPECT_NE(d.error().find("version 2 is not supported (this is version 4)"), std::string::npos)
      << d.error();
  EXPECT_EQ(HeaderVersion(old), 2);
  EXPECT_EQ(HeaderVersion({"vida/x HELLO"}), std::nullopt);
  EXPECT_EQ(HeaderVersion({"junk"}), std::nullopt);
  EXPECT_EQ(Encode(Refuse{d.error()}, 2)[0], "vida/2 REFUSE");
}

// The bytes a peer of today sends and expects: typed messages must not change them.
TEST(Proto, WireBytesAndReasonsAreUnchanged) {
  EXPECT_EQ(Encode(MakeBye(ByeReason::kCampaignComplete)),
            (std::vector<std::string>{"vida/4 BYE", R"({"reason":"campaign complete"})"}));
  EXPECT_EQ(Encode(MakeBye(ByeReason::kUnknownSession))[1],
            R"({"reason":"unknown session: say HELLO again"})");
  EXPECT_EQ(Encode(MakeBye(ByeReason::kMalformed))[1],
            R"({"reason":"too many malformed messages"})");
  EXPECT_EQ(Encode(MakeBye(ByeReason::kDrained))[1], R"({"reason":"drained"})");
  for (ByeReason r : {ByeReason::kCampaignComplete, ByeReason::kUnknownSession,
                      ByeReason::kMalformed, ByeReason::kDrained}) {
    const auto d = Decode({"vida/4 BYE", nlohmann::json{{"reason", ByeText(r)}}.dump()});
    ASSERT_TRUE(d);
    EXPECT_EQ(std::get<Bye>(*d).reason, r) << ByeText(r);
  }
  EXPECT_EQ(
      Encode(Welcome{"c", 1.0, 3, 600.0, 2, nlohmann::json::object(), nlohmann::json::object()})[1],
      R"({"campaign":"c","heartbeat_s":1.0,"integrator":{},"job_timeout_s":600.0,)"
      R"("liveness":3,"model":{},"prefetch_per_thread":2})");
  EXPECT_EQ(Encode(Failure{"j", FailureKind::kPermanent, "m", 0})[1],
            R"({"credit":0,"job":"j","message":"m","retryable":false})");
  Heartbeat hb{std::vector<std::string>{"a"}, std::vector<std::string>{}};
  EXPECT_EQ(Encode(hb)[1], R"({"held":["a"],"running":[]})");
  EXPECT_EQ(Encode(Heartbeat{})[1], "{}");
}

// A bad job or result in a batch is kept with its id, not a reason to refuse the whole message.
TEST(Proto, BadEntriesOfABatchAreKeptApart) {
  Result good;
  good.job = "ok";
  nlohmann::json bad = ToJson(good);
  bad["job"] = "bad";
  bad["o1"] = 7;
  const auto d = Decode(
      {"vida/4 RESULT", nlohmann::json{{"results", {bad, ToJson(good)}}, {"credit", 2}}.dump()});
  ASSERT_TRUE(d);
  const auto& r = std::get<Results>(*d);
  ASSERT_EQ(r.results.size(), 1u);
  EXPECT_EQ(r.results[0].job, "ok");
  ASSERT_EQ(r.bad.size(), 1u);
  EXPECT_EQ(r.bad[0].position, 0u);
  EXPECT_EQ(r.bad[0].job, "bad");
  EXPECT_EQ(r.credit, 2);
  const auto j = Decode({"vida/4 JOB", R"({"jobs":[{"id":"x","kind":"nonsense"}]})"});
  ASSERT_TRUE(j);
  ASSERT_EQ(std::get<Jobs>(*j).bad.size(), 1u);
  EXPECT_EQ(std::get<Jobs>(*j).bad[0].id, "x");
}

TEST(ModelJson, RoundTripsExactly) {
  const model::ModelSpec m = testing::PaperModel();
  auto back = ModelFromJson(nlohmann::json::parse(ModelToJson(m).dump()));
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(ModelToJson(*back), ModelToJson(m));
  EXPECT_EQ(back->supports[1].mass, 11440);
  dynamics::SimulationOptions o;
  o.integrator = dynamics::IntegratorKind::kNewmark;
  o.newmark_dt = 2e-5;
  auto oi = IntegratorFromJson(IntegratorToJson(o));
  ASSERT_TRUE(oi);
  EXPECT_EQ(oi->integrator, dynamics::IntegratorKind::kNewmark);
  EXPECT_EQ(oi->newmark_dt, 2e-5);
  EXPECT_FALSE(ModelFromJson({{"pipe", 1}}));
}

TEST(Hash, Sha256KnownAnswerAndRecordHash) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(RecordHash(0.01, {1, 2}), RecordHash(0.01, {1, 2}));
  EXPECT_NE(RecordHash(0.01, {1, 2}), RecordHash(0.02, {1, 2}));
  EXPECT_NE(RecordHash(0.01, {1, 2}), RecordHash(0.01, {1, 2.0000001}));
}

}  // namespace
}  // namespace vida::proto
