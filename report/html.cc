#include <string>
#include <string_view>

#include "report/report_data.h"

extern "C" {
extern const char vida_asset_plotly[], vida_asset_plotly_end[];
extern const char vida_asset_report_js[], vida_asset_report_js_end[];
extern const char vida_asset_report_css[], vida_asset_report_css_end[];
}

namespace vida::report {

std::string_view Asset(const char* begin, const char* end) {
  return {begin, static_cast<size_t>(end - begin)};
}

std::string ScriptSafe(std::string s) {
  for (size_t i = 0; (i = s.find("</", i)) != std::string::npos; i += 3) s.replace(i, 2, "<\\/");
  for (size_t i = 0; (i = s.find("<!--", i)) != std::string::npos; i += 5)
    s.replace(i, 4, "<\\!--");
  return s;
}

namespace {

std::string Escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    if (c == '<')
      r += "&lt;";
    else if (c == '>')
      r += "&gt;";
    else if (c == '&')
      r += "&amp;";
    else
      r += c;
  }
  return r;
}

}  // namespace

std::string RenderHtml(const nlohmann::json& data, bool live) {
  const std::string name = data.contains("campaign") ? data["campaign"].value("name", "") : "";
  std::string h;
  h.reserve(5u << 20);
  h += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>vida — " +
       Escape(name) + "</title>\n<style>\n";
  h += Asset(vida_asset_report_css, vida_asset_report_css_end);
  h += "</style>\n<script>\n";
  h += Asset(vida_asset_plotly, vida_asset_plotly_end);
  h += "\n</script>\n</head><body>\n<header><h1 id=\"title\">vida</h1><p>";
  h += live ? "Live status of a running campaign (refreshes itself)" : "Campaign report";
  h += " — plots are interactive: zoom, pan, hover, double-click to reset.</p></header>\n<main "
       "id=\"vida\"></main>\n";
  h += "<script>\nwindow.VIDA_LIVE = ";
  h += live ? "true" : "false";
  h += ";\nwindow.VIDA_DATA = ";
  h += ScriptSafe(data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  h += ";\n</script>\n<script>\n";
  h += Asset(vida_asset_report_js, vida_asset_report_js_end);
  h += "\n</script>\n</body></html>\n";
  return h;
}

}  // namespace vida::report
