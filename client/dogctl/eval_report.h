// The outputs of dogctl eval: report.json (schemas/eval_report.schema.json), a plain-text table,
// ROC pictures (roc.png overall, roc_<scenario>.png per scenario family) and report.html with the
// tables and the pictures embedded (data: URIs), so the HTML is one self-contained file.
#ifndef DOG_CLIENT_DOGCTL_EVAL_REPORT_H_
#define DOG_CLIENT_DOGCTL_EVAL_REPORT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/dogctl/eval_runner.h"
#include "core/eval/evaluation.h"
#include "nlohmann/json.hpp"

namespace dog::dogctl {

inline constexpr int kReportRocPoints = 512;  // ROC points kept per curve in the JSON

// The JSON report. Per method and group: accuracy, precision, recall, f1, tp, fp, fn, tn (at the
// method's threshold), auc, occupied_cells, dynamic_cells, frames, headings and the ROC.
nlohmann::json EvalReportJson(const eval::Evaluation& evaluation, const EvalRunSettings& settings);

// Methods side by side, overall and per scenario.
std::string EvalTable(const eval::Evaluation& evaluation, const EvalRunSettings& settings);

// Writes report.json, roc*.png and report.html into `dir` (created).
absl::Status WriteEvalReport(const eval::Evaluation& evaluation, const EvalRunSettings& settings,
                             const std::string& dir);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_EVAL_REPORT_H_
