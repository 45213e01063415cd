#include "pipeline/run_facts.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "reports/html.h"

namespace demoplan {
namespace {

const nlohmann::json* IngestRecord(const nlohmann::json& record) {
  const auto stages = record.find("stages");
  if (stages == record.end() || !stages->is_array()) return nullptr;
  for (const auto& s : *stages) {
    if (s.value("name", "") == "ingest") return &s;
  }
  return nullptr;
}

std::string Seconds(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, s < 10 ? "%.2f s" : "%.1f s", s);
  return buffer;
}

std::string Row(const std::string& name, const std::string& value) {
  return "<tr><th>" + HtmlEscape(name) + "</th><td>" + HtmlEscape(value) + "</td></tr>\n";
}

// The parameter names of `--set NAME=VALUE` arguments.
std::vector<std::string> SetNames(const nlohmann::json& record) {
  std::vector<std::string> names;
  for (const auto& s : record.value("set", nlohmann::json::array())) {
    const std::string text = s.get<std::string>();
    names.push_back(text.substr(0, text.find('=')));
  }
  return names;
}

}  // namespace

std::string RunFactsHtml(const nlohmann::json& record) {
  std::string html = "<table class=\"run\">\n<caption>This run</caption>\n";
  html += Row("run id", record.value("run_id", ""));
  html += Row("date", record.value("started", "") + " to " + record.value("finished", "") + " (UTC)");
  html += Row("dataset", record.value("dataset", ""));
  if (const nlohmann::json* ingest = IngestRecord(record)) {
    const std::string hash = ingest->value("content_hash", "");
    html += Row("dataset fingerprint",
                hash.substr(0, 16) + " (content hash of the ingested trajectories; " +
                    std::to_string(ingest->value("files", nlohmann::json::object()).size()) + " files read)");
    html += Row("ingest", std::string(ingest->value("reused", false) ? "reused" : "computed") + ", key " +
                              ingest->value("key", "").substr(0, 16) + ", " + Seconds(ingest->value("seconds", 0.0)) +
                              (ingest->value("summary", "").empty() ? "" : ": " + ingest->value("summary", "")));
  }
  std::string sets;
  for (const auto& s : record.value("set", nlohmann::json::array())) sets += (sets.empty() ? "" : ", ") + s.get<std::string>();
  html += Row("given with --set", record.contains("set") ? (sets.empty() ? "none" : sets) : "not recorded by this run");
  html += "</table>\n";
  return html;
}

std::string WithRunFacts(std::string html, const nlohmann::json& record) {
  const std::string heading = "<h2 id=\"provenance\">";
  std::size_t at = html.find(heading);
  if (at == std::string::npos) return html;
  at = html.find("</h2>\n", at);
  if (at == std::string::npos) return html;
  html.insert(at + 6, RunFactsHtml(record));
  for (const std::string& name : SetNames(record)) {
    const std::string cell = "<td data-param=\"" + HtmlEscape(name) + "\">";
    const std::size_t c = html.find(cell);
    if (c == std::string::npos) continue;
    const std::size_t content = c + cell.size();
    const bool empty = html.compare(content, 5, "</td>") == 0;
    html.insert(content, std::string("<strong>--set</strong>") + (empty ? "" : "; "));
  }
  return html;
}

}  // namespace demoplan
