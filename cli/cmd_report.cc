// vida report --db FILE -o report.html: one self-contained HTML file (plotly.js inlined; opens
// from disk, offline) with the campaign's plots, configuration, failures and timings.
#include <cstdio>
#include <fstream>
#include <memory>

#include "cli/commands.h"
#include "cli/common.h"
#include "report/report_data.h"
#include "report/variants_report.h"
#include "store/variants.h"

namespace vida::cli {

namespace {

struct ReportCmd {
  std::string db, out = "report.html";
  bool no_waves = false, json = false;
};

// Writes `data` to o.out: as JSON with --json, else as the page `html` renders.
void Write(const ReportCmd& o, const nlohmann::json& data,
           std::string (*html)(const nlohmann::json&)) {
  std::ofstream out(o.out, std::ios::binary);
  if (!out) BadInput(o.out + ": cannot be opened for writing");
  if (o.json)
    out << data.dump(1) << "\n";
  else
    out << html(data);
  out.close();
  if (!out) BadInput(o.out + ": write failed");
}

std::string CampaignPage(const nlohmann::json& data) { return report::RenderHtml(data, false); }

// A variants campaign's database: its own page (report/variants_report.h).
void VariantsReport(const ReportCmd& o) {
  auto data = report::BuildVariantsReport(o.db);
  if (!data) BadInput(data.error());
  Write(o, *data, report::RenderVariantsHtml);
  std::printf("wrote %s: variants campaign '%s', %zu variants, %zu candidate designs\n",
              o.out.c_str(), (*data)["name"].get<std::string>().c_str(), (*data)["variants"].size(),
              (*data)["candidates"].size());
}

void Report(const ReportCmd& o) {
  if (store::IsVariantsDatabase(o.db)) return VariantsReport(o);
  report::ReportOptions ro;
  ro.waves = !o.no_waves;
  auto data = report::BuildReport(o.db, ro);
  if (!data) BadInput(data.error());
  Write(o, *data, CampaignPage);
  const auto& j = (*data)["status"]["jobs"];
  std::printf("wrote %s: campaign '%s', %ld of %ld jobs done\n", o.out.c_str(),
              (*data)["campaign"]["name"].get<std::string>().c_str(), j.value("done", 0L),
              j.value("total", 0L));
}

}  // namespace

void AddReportCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ReportCmd>();
  CLI::App* r =
      app.add_subcommand("report", "write a self-contained HTML report of a campaign database");
  r->add_option("--db", o->db, "campaign database")->required();
  r->add_option("-o,--out", o->out, "output file")->capture_default_str();
  r->add_flag("--no-waves", o->no_waves,
              "skip the dispersion and FRF plots (computed from the model)");
  r->add_flag("--json", o->json, "write the report's data as JSON instead of HTML");
  r->callback([o, &exit_code] {
    Report(*o);
    exit_code = kOk;
  });
}

}  // namespace vida::cli
