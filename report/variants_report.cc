#include "report/variants_report.h"

#include <filesystem>
#include <map>
#include <utility>

#include "report/report_data.h"
#include "store/variants.h"

extern "C" {
extern const char vida_asset_plotly[], vida_asset_plotly_end[];
extern const char vida_asset_report_css[], vida_asset_report_css_end[];
extern const char vida_asset_variants_js[], vida_asset_variants_js_end[];
}

namespace vida::report {

namespace {

template <typename T>
nlohmann::json Opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

}  // namespace

Expected<nlohmann::json> BuildVariantsReport(const std::string& db_path) {
  auto vs = store::VariantsStore::Open(db_path, /*read_only=*/true);
  if (!vs) return Error{vs.error()};
  auto rows = (*vs)->Variants();
  if (!rows) return Error{rows.error()};
  auto robustness = (*vs)->Robustness();
  if (!robustness) return Error{robustness.error()};
  auto text = (*vs)->ConfigText();
  if (!text) return Error{text.error()};
  nlohmann::json d = {{"kind", "variants"},
                      {"name", std::filesystem::path(db_path).stem().string()},
                      {"database", db_path},
                      {"folder", store::VariantsFolder(db_path)},
                      {"config_text", Opt(*text)},
                      {"variants", nlohmann::json::array()},
                      {"candidates", nlohmann::json::array()},
                      {"robust", nullptr}};
  for (const store::VariantRow& r : *rows)
    d["variants"].push_back({{"name", r.name},
                             {"database", r.database},
                             {"overrides", r.overrides},
                             {"state", r.state},
                             {"results_from", Opt(r.results_from)},
                             {"jobs", Opt(r.jobs)},
                             {"done", Opt(r.done)},
                             {"failed", Opt(r.failed)},
                             {"choose_by", Opt(r.choose_by)},
                             {"decision", Opt(r.decision)},
                             {"reason", Opt(r.reason)},
                             {"chosen_gap_m", Opt(r.chosen_gap)},
                             {"chosen_cor", Opt(r.chosen_cor)},
                             {"first_gap_m", Opt(r.first_gap)},
                             {"first_cor", Opt(r.first_cor)}});
  std::map<std::pair<double, double>, size_t> index;
  for (const store::RobustnessRow& r : *robustness) {
    const std::pair<double, double> key{r.gap_m, r.cor};
    if (!index.count(key)) {
      index[key] = d["candidates"].size();
      d["candidates"].push_back({{"gap_m", r.gap_m},
                                 {"cor", r.cor},
                                 {"chosen_by", Opt(r.chosen_by)},
                                 {"worst_regret", Opt(r.worst_regret)},
                                 {"robust", r.robust},
                                 {"cells", nlohmann::json::array()}});
    }
    nlohmann::json& c = d["candidates"][index[key]];
    c["cells"].push_back({{"variant", r.variant},
                          {"score_kind", r.score_kind},
                          {"score", Opt(r.score)},
                          {"rank", Opt(r.rank)},
                          {"regret", Opt(r.regret)},
                          {"compares", r.compares}});
    if (r.robust)
      d["robust"] = {{"gap_m", r.gap_m}, {"cor", r.cor}, {"worst_regret", Opt(r.worst_regret)}};
  }
  return d;
}

std::string RenderVariantsHtml(const nlohmann::json& data) {
  std::string h;
  h.reserve(5u << 20);
  h += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>vida — variants "
       "of ";
  std::string name = data.value("name", "");
  for (char c : name)
    h += c == '<' ? std::string("&lt;") : c == '&' ? std::string("&amp;") : std::string(1, c);
  h += "</title>\n<style>\n";
  h += Asset(vida_asset_report_css, vida_asset_report_css_end);
  h += "</style>\n<script>\n";
  h += Asset(vida_asset_plotly, vida_asset_plotly_end);
  h += "\n</script>\n</head><body>\n<header><h1 id=\"title\">vida</h1><p>Variants report — one "
       "campaign under several modelling choices (docs/variants.md)</p></header>\n<main "
       "id=\"vida\"></main>\n<script>\nwindow.VIDA_DATA = ";
  h += ScriptSafe(data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  h += ";\n</script>\n<script>\n";
  h += Asset(vida_asset_variants_js, vida_asset_variants_js_end);
  h += "\n</script>\n</body></html>\n";
  return h;
}

}  // namespace vida::report
