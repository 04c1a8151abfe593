#include "client/dogctl/eval_report.h"

#include <cctype>
#include <cmath>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/dogctl/dog_render.h"
#include "client/dogctl/line_plot.h"
#include "client/dogctl/output_files.h"

namespace dog::dogctl {
namespace {

using nlohmann::json;

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json HeadingJson(const eval::HeadingErrorStats& s) {
  return {{"mean_deg", NumberOrNull(s.mean_deg)},
          {"std_deg", NumberOrNull(s.std_deg)},
          {"count", s.count}};
}

json SummaryJson(const eval::MethodSummary& m, bool with_cnn) {
  const eval::RocCurve roc = eval::Downsample(m.roc, kReportRocPoints);
  json thresholds = json::array();
  for (double t : roc.thresholds) thresholds.push_back(NumberOrNull(t));
  const eval::Confusion& c = m.at_threshold.confusion;
  json headings = {{"velocity", HeadingJson(m.heading_velocity)},
                   {"velocity_faster_than_2mps", HeadingJson(m.heading_velocity_fast)}};
  if (with_cnn) {
    headings["cnn"] = HeadingJson(m.heading_cnn);
    headings["cnn_faster_than_2mps"] = HeadingJson(m.heading_cnn_fast);
  }
  return {{"frames", m.frames},
          {"occupied_cells", m.occupied_cells},
          {"dynamic_cells", m.dynamic_cells},
          {"accuracy", m.at_threshold.accuracy},
          {"precision", m.at_threshold.precision},
          {"recall", m.at_threshold.recall},
          {"f1", m.at_threshold.f1},
          {"tp", c.tp},
          {"fp", c.fp},
          {"fn", c.fn},
          {"tn", c.tn},
          {"auc", m.auc},
          {"headings", headings},
          {"roc", {{"fpr", roc.fpr}, {"tpr", roc.tpr}, {"thresholds", thresholds}}}};
}

json GroupJson(const eval::Evaluation& e, const EvalRunSettings& s, const std::string& group) {
  json out = json::object();
  for (const EvalMethod& m : s.methods) {
    out[m.name] = SummaryJson(e.Summarize(group, m.name), m.orientation);
  }
  return out;
}

absl::StatusOr<std::string> RocPng(const eval::Evaluation& e, const EvalRunSettings& s,
                                   const std::string& group) {
  LinePlot plot;
  plot.title = absl::StrCat("ROC on occupied cells", group.empty() ? "" : " - " + group);
  plot.x_label = "false positive rate";
  plot.y_label = "true positive rate";
  plot.x_max = plot.y_max = 1.0;
  plot.diagonal = true;
  plot.legend_bottom = true;
  for (const EvalMethod& m : s.methods) {
    const eval::MethodSummary summary = e.Summarize(group, m.name);
    const eval::RocCurve roc = eval::Downsample(summary.roc, 2000);
    plot.series.push_back(
        {absl::StrFormat("%s (AUC %.4f)", m.name, summary.auc), roc.fpr, roc.tpr, false});
  }
  auto image = DrawLinePlot(plot);
  if (!image.ok()) return image.status();
  return render::EncodePng(*image);
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string HtmlTable(const eval::Evaluation& e, const EvalRunSettings& s,
                      const std::string& group) {
  std::string html =
      "<table><tr><th>method</th><th>threshold</th><th>accuracy</th><th>precision</th>"
      "<th>recall</th><th>F1</th><th>AUC</th><th>occupied cells</th><th>heading error (velocity)"
      "</th><th>heading error (CNN)</th></tr>\n";
  for (const EvalMethod& m : s.methods) {
    const eval::MethodSummary x = e.Summarize(group, m.name);
    auto heading = [](const eval::HeadingErrorStats& h) {
      return h.count == 0 ? std::string("-")
                          : absl::StrFormat("%.2f&deg; &plusmn; %.2f (n=%d)", h.mean_deg, h.std_deg,
                                            h.count);
    };
    absl::StrAppendFormat(
        &html,
        "<tr><td>%s</td><td>%.3g</td><td>%.2f %%</td><td>%.2f %%</td><td>%.2f "
        "%%</td><td>%.4f</td><td>%.4f</td><td>%d</td><td>%s</td><td>%s</td></tr>\n",
        HtmlEscape(m.name), m.threshold, 100 * x.at_threshold.accuracy,
        100 * x.at_threshold.precision, 100 * x.at_threshold.recall, x.at_threshold.f1, x.auc,
        x.occupied_cells, heading(x.heading_velocity), heading(x.heading_cnn));
  }
  return html + "</table>\n";
}

}  // namespace

json EvalReportJson(const eval::Evaluation& evaluation, const EvalRunSettings& settings) {
  json methods = json::array();
  for (const EvalMethod& m : settings.methods) {
    methods.push_back({{"name", m.name},
                       {"kind", m.baseline ? "baseline" : "cnn"},
                       {"version", m.version},
                       {"threshold", ShortestDouble(m.threshold)},
                       {"orientation_heads", m.orientation}});
  }
  json per_scenario = json::object();
  for (const std::string& g : evaluation.groups())
    per_scenario[g] = GroupJson(evaluation, settings, g);
  return {{"format", "dogctl-eval"},
          {"version", 1},
          {"occupancy_threshold", ShortestDouble(settings.occupancy_threshold)},
          {"fast_speed_mps", evaluation.settings().fast_speed_mps},
          {"recordings", settings.recordings},
          {"methods", methods},
          {"overall", GroupJson(evaluation, settings, "")},
          {"per_scenario", per_scenario}};
}

std::string EvalTable(const eval::Evaluation& evaluation, const EvalRunSettings& settings) {
  std::string out =
      absl::StrFormat("occupied cells: BetP(O) >= %g\n%-14s %-16s %8s %9s %8s %8s %8s %8s %10s\n",
                      settings.occupancy_threshold, "scenario", "method", "accuracy", "precision",
                      "recall", "F1", "AUC", "cells", "hdg-vel");
  std::vector<std::string> groups = {""};
  for (const std::string& g : evaluation.groups()) groups.push_back(g);
  for (const std::string& g : groups) {
    for (const EvalMethod& m : settings.methods) {
      const eval::MethodSummary x = evaluation.Summarize(g, m.name);
      // A group with no matched object has no heading error: "-", not nan.
      const std::string heading = x.heading_velocity.count > 0
                                      ? absl::StrFormat("%9.2f°", x.heading_velocity.mean_deg)
                                      : absl::StrFormat("%9s ", "-");
      absl::StrAppendFormat(&out, "%-14s %-16s %7.2f%% %8.2f%% %7.2f%% %8.4f %8.4f %8d %s\n",
                            g.empty() ? "(all)" : g, m.name, 100 * x.at_threshold.accuracy,
                            100 * x.at_threshold.precision, 100 * x.at_threshold.recall,
                            x.at_threshold.f1, x.auc, x.occupied_cells, heading);
    }
  }
  return out;
}

absl::Status WriteEvalReport(const eval::Evaluation& evaluation, const EvalRunSettings& settings,
                             const std::string& dir) {
  if (absl::Status s = EnsureDirectory(dir); !s.ok()) return s;
  if (absl::Status s = io::WriteFileAtomic(JoinPath(dir, "report.json"),
                                           EvalReportJson(evaluation, settings).dump(1) + "\n");
      !s.ok()) {
    return s;
  }
  std::string html = absl::StrCat(
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>dogctl eval</title><style>"
      "body{font-family:sans-serif} table{border-collapse:collapse} td,th{border:1px solid #ccc;"
      "padding:3px 8px;text-align:right}</style></head><body>\n<h1>Evaluation on occupied "
      "cells</h1>\n<p>Occupied: BetP(O) &ge; ",
      settings.occupancy_threshold, ". Recordings: ");
  for (const std::string& r : settings.recordings) absl::StrAppend(&html, HtmlEscape(r), " ");
  absl::StrAppend(&html, "</p>\n");
  std::vector<std::string> groups = {""};
  for (const std::string& g : evaluation.groups()) groups.push_back(g);
  for (const std::string& g : groups) {
    auto png = RocPng(evaluation, settings, g);
    if (!png.ok()) return png.status();
    std::string safe = g;
    for (char& c : safe) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
    }
    const std::string file = g.empty() ? "roc.png" : absl::StrCat("roc_", safe, ".png");
    if (absl::Status s = io::WriteFileAtomic(JoinPath(dir, file), *png); !s.ok()) return s;
    absl::StrAppend(&html, "<h2>", g.empty() ? "All scenarios" : "Scenario " + HtmlEscape(g),
                    "</h2>\n", HtmlTable(evaluation, settings, g),
                    "<p><img alt=\"ROC\" src=\"data:image/png;base64,", absl::Base64Escape(*png),
                    "\"></p>\n");
  }
  absl::StrAppend(&html, "</body></html>\n");
  return io::WriteFileAtomic(JoinPath(dir, "report.html"), html);
}

}  // namespace dog::dogctl
