#include "core/engine/model_description.h"

#include <cmath>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace dog::engine {
namespace {

constexpr std::pair<Architecture, const char*> kArchitectures[] = {
    {Architecture::kVggFcn32s, "vgg_fcn32s"},   {Architecture::kVggFcn16s, "vgg_fcn16s"},
    {Architecture::kVggFcn8s, "vgg_fcn8s"},     {Architecture::kAlexFcn32s, "alex_fcn32s"},
    {Architecture::kAlexFcn16s, "alex_fcn16s"}, {Architecture::kAlexFcn4s, "alex_fcn4s"},
};
constexpr std::pair<OrientationHeads, const char*> kHeads[] = {
    {OrientationHeads::kNone, "none"},
    {OrientationHeads::kTanh, "tanh"},
    {OrientationHeads::kLinear, "linear"},
};

absl::Status Malformed(const std::string& key, const std::string& value, const char* expected) {
  return absl::InvalidArgumentError(
      absl::StrCat("model metadata '", key, "' is '", value, "'; expected ", expected));
}

class Reader {
 public:
  explicit Reader(const std::map<std::string, std::string>& props) : props_(props) {}

  absl::StatusOr<std::string> Required(const std::string& key) {
    used_.push_back(key);
    auto it = props_.find(key);
    if (it == props_.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("model metadata is missing the key '", key, "' (docs/model-format.md)"));
    }
    return it->second;
  }

  absl::StatusOr<int> Int(const std::string& key, int lo, int hi) {
    auto value = Required(key);
    if (!value.ok()) return value.status();
    int out = 0;
    if (!absl::SimpleAtoi(*value, &out) || out < lo || out > hi) {
      return Malformed(key, *value, absl::StrCat("an integer in [", lo, ", ", hi, "]").c_str());
    }
    return out;
  }

  absl::StatusOr<float> Float(const std::string& key, float lo, float hi, bool open_lo) {
    auto value = Required(key);
    if (!value.ok()) return value.status();
    float out = 0;
    if (!absl::SimpleAtof(*value, &out) || !std::isfinite(out) || out > hi ||
        (open_lo ? out <= lo : out < lo)) {
      return Malformed(
          key, *value,
          absl::StrCat("a number in ", open_lo ? "(" : "[", lo, ", ", hi, "]").c_str());
    }
    return out;
  }

  absl::StatusOr<bool> Bool(const std::string& key) {
    auto value = Required(key);
    if (!value.ok()) return value.status();
    if (*value == "true") return true;
    if (*value == "false") return false;
    return Malformed(key, *value, "'true' or 'false'");
  }

  const std::vector<std::string>& used() const { return used_; }

 private:
  const std::map<std::string, std::string>& props_;
  std::vector<std::string> used_;
};

template <typename Enum, std::size_t N>
absl::StatusOr<Enum> ParseEnum(const std::pair<Enum, const char*> (&table)[N],
                               const std::string& key, const std::string& value) {
  std::vector<std::string> names;
  for (const auto& [e, name] : table) {
    if (value == name) return e;
    names.push_back(absl::StrCat("'", name, "'"));
  }
  return Malformed(key, value, absl::StrCat("one of ", absl::StrJoin(names, ", ")).c_str());
}

absl::StatusOr<std::map<std::string, double>> ParseMetrics(const std::string& value) {
  std::map<std::string, double> out;
  if (value.empty()) return out;
  for (absl::string_view item : absl::StrSplit(value, ';', absl::SkipWhitespace())) {
    std::pair<absl::string_view, absl::string_view> kv = absl::StrSplit(item, '=');
    const auto name = absl::StripAsciiWhitespace(kv.first);
    double number = 0;
    if (name.empty() || !absl::SimpleAtod(absl::StripAsciiWhitespace(kv.second), &number) ||
        !std::isfinite(number) || out.count(std::string(name)) != 0) {
      return Malformed("dog.metrics", value,
                       "'name=number' pairs separated by ';' with unique names (or empty)");
    }
    out[std::string(name)] = number;
  }
  return out;
}

}  // namespace

const char* ArchitectureName(Architecture arch) {
  for (const auto& [a, name] : kArchitectures) {
    if (a == arch) return name;
  }
  return "unknown";
}

const char* OrientationHeadsName(OrientationHeads heads) {
  for (const auto& [h, name] : kHeads) {
    if (h == heads) return name;
  }
  return "unknown";
}

absl::StatusOr<ModelDescription> ParseModelDescription(
    const std::map<std::string, std::string>& props) {
  Reader r(props);
  ModelDescription d;
#define DOG_ASSIGN(lhs, expr)         \
  do {                                \
    auto _v = (expr);                 \
    if (!_v.ok()) return _v.status(); \
    lhs = *std::move(_v);             \
  } while (0)
  DOG_ASSIGN(d.format_version, r.Int("dog.format_version", 1, 1));
  std::string text;
  DOG_ASSIGN(text, r.Required("dog.architecture"));
  DOG_ASSIGN(d.architecture, ParseEnum(kArchitectures, "dog.architecture", text));
  DOG_ASSIGN(d.encoding.combination, r.Int("dog.input_encoding", 1, 5));
  DOG_ASSIGN(d.encoding.range_t, r.Float("dog.input_range", 0.0f, 1e6f, /*open_lo=*/true));
  DOG_ASSIGN(d.encoding.discretize_8bit, r.Bool("dog.discretized_8bit"));
  DOG_ASSIGN(d.rows, r.Int("dog.rows", 1, kMaxGridDim));
  DOG_ASSIGN(d.cols, r.Int("dog.cols", 1, kMaxGridDim));
  DOG_ASSIGN(d.stride, r.Int("dog.stride", 1, 1024));
  DOG_ASSIGN(text, r.Required("dog.classes"));
  d.classes = absl::StrSplit(text, ',');
  for (std::size_t i = 0; i < d.classes.size(); ++i) {
    if (d.classes[i].empty()) {
      return Malformed("dog.classes", text, "comma-separated non-empty class names");
    }
    if (d.classes[i] == "dynamic") d.dynamic_class = static_cast<int>(i);
  }
  if (d.classes.size() < 2 || d.dynamic_class < 0) {
    return Malformed("dog.classes", text, "at least two class names, one of them 'dynamic'");
  }
  DOG_ASSIGN(text, r.Required("dog.orientation_heads"));
  DOG_ASSIGN(d.orientation_heads, ParseEnum(kHeads, "dog.orientation_heads", text));
  DOG_ASSIGN(d.decision_threshold, r.Float("dog.decision_threshold", 0.0f, 1.0f, true));
  DOG_ASSIGN(d.training_data, r.Required("dog.training_data"));
  DOG_ASSIGN(text, r.Required("dog.metrics"));
  DOG_ASSIGN(d.metrics, ParseMetrics(text));
#undef DOG_ASSIGN
  for (const auto& [key, value] : props) {
    bool known = false;
    for (const auto& u : r.used()) known = known || u == key;
    if (!known) d.extra[key] = value;
  }
  return d;
}

std::map<std::string, std::string> ToMetadataProps(const ModelDescription& d) {
  std::map<std::string, std::string> p = d.extra;
  p["dog.format_version"] = absl::StrCat(d.format_version);
  p["dog.architecture"] = ArchitectureName(d.architecture);
  p["dog.input_encoding"] = absl::StrCat(d.encoding.combination);
  p["dog.input_range"] = absl::StrCat(d.encoding.range_t);
  p["dog.discretized_8bit"] = d.encoding.discretize_8bit ? "true" : "false";
  p["dog.rows"] = absl::StrCat(d.rows);
  p["dog.cols"] = absl::StrCat(d.cols);
  p["dog.stride"] = absl::StrCat(d.stride);
  p["dog.classes"] = absl::StrJoin(d.classes, ",");
  p["dog.orientation_heads"] = OrientationHeadsName(d.orientation_heads);
  p["dog.decision_threshold"] = absl::StrCat(d.decision_threshold);
  p["dog.training_data"] = d.training_data;
  std::vector<std::string> metrics;
  for (const auto& [k, v] : d.metrics) metrics.push_back(absl::StrCat(k, "=", v));
  p["dog.metrics"] = absl::StrJoin(metrics, ";");
  return p;
}

}  // namespace dog::engine
