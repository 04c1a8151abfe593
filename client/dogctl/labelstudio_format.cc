#include "client/dogctl/labelstudio_format.h"

#include <cmath>
#include <map>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "client/dogctl/json_fields.h"

namespace dog::dogctl {

using json_fields::Json;
using json_fields::Path;

std::string ToLabelStudioTasks(const AnnotationSet& set, const std::string& image_root) {
  Json tasks = Json::array();
  for (const FrameAnnotation& frame : set.frames) {
    Json result = Json::array();
    double score_sum = 0.0;
    int scored = 0;
    for (std::size_t k = 0; k < frame.regions.size(); ++k) {
      const Region& region = frame.regions[k];
      const std::string id = absl::StrCat("f", frame.frame_index, "r", k + 1);
      Json points = Json::array();
      for (const PixelPoint& p : region.polygon) {
        points.push_back({100.0 * p.x / frame.width, 100.0 * p.y / frame.height});
      }
      Json polygon = {
          {"id", id},
          {"type", "polygonlabels"},
          {"from_name", "label"},
          {"to_name", "image"},
          {"original_width", frame.width},
          {"original_height", frame.height},
          {"image_rotation", 0},
          {"value", {{"points", points}, {"closed", true}, {"polygonlabels", {region.label}}}}};
      if (region.score.has_value()) {
        polygon["score"] = *region.score;
        score_sum += *region.score;
        ++scored;
      }
      result.push_back(polygon);
      if (region.heading_deg.has_value()) {
        result.push_back({{"id", id},
                          {"type", "number"},
                          {"from_name", "heading"},
                          {"to_name", "image"},
                          {"original_width", frame.width},
                          {"original_height", frame.height},
                          {"image_rotation", 0},
                          {"value", {{"points", points}, {"number", *region.heading_deg}}}});
      }
    }
    Json prediction = {{"model_version", set.model_version}, {"result", result}};
    prediction["score"] = scored > 0 ? score_sum / scored : 0.0;
    tasks.push_back({{"id", frame.frame_index + 1},
                     {"data",
                      {{"image", image_root + frame.image_name},
                       {"frame_index", frame.frame_index},
                       {"recording", set.recording}}},
                     {"predictions", Json::array({prediction})}});
  }
  return tasks.dump(1) + "\n";
}

std::string LabelStudioConfigXml() {
  return R"xml(<View>
  <Header value="Dynamic objects in the DOG (one cell per pixel; colour = direction of motion)"/>
  <Image name="image" value="$image" zoom="true" zoomControl="true"/>
  <PolygonLabels name="label" toName="image" strokeWidth="1" pointSize="small" opacity="0.4">
    <Label value="dynamic" background="#ff0000"/>
  </PolygonLabels>
  <Number name="heading" toName="image" perRegion="true" min="-180" max="180" step="1"
          required="false"/>
</View>
)xml";
}

namespace {

// Regions of one annotation or prediction result list.
absl::StatusOr<std::vector<Region>> RegionsOf(const Json& result, const std::string& where,
                                              int* width, int* height) {
  std::map<std::string, std::size_t> by_id;
  std::vector<Region> regions;
  std::map<std::string, int> headings;
  for (std::size_t i = 0; i < result.size(); ++i) {
    const Json& r = result[i];
    const std::string rw = Path(where, i);
    auto type = json_fields::String(r, "type", rw);
    if (!type.ok()) return type.status();
    auto value = json_fields::Object(r, "value", rw);
    if (!value.ok()) return value.status();
    const Json* id_json = json_fields::Find(r, "id");
    const std::string id = id_json != nullptr && id_json->is_string() ? id_json->get<std::string>()
                                                                      : absl::StrCat("#", i);
    if (*type == "number") {
      auto number = json_fields::OptionalNumber(**value, "number", Path(rw, "value"));
      if (!number.ok()) return number.status();
      if (number->has_value()) headings[id] = HeadingDegrees(**number * std::numbers::pi / 180.0);
      continue;
    }
    if (*type != "polygonlabels") continue;
    auto w = json_fields::Number(r, "original_width", rw);
    if (!w.ok()) return w.status();
    auto h = json_fields::Number(r, "original_height", rw);
    if (!h.ok()) return h.status();
    if (*w < 1 || *h < 1) {
      return absl::InvalidArgumentError(rw + ": original_width/original_height must be >= 1");
    }
    *width = static_cast<int>(std::min(*w, 1e6));
    *height = static_cast<int>(std::min(*h, 1e6));
    auto points = json_fields::Array(**value, "points", Path(rw, "value"));
    if (!points.ok()) return points.status();
    Region region;
    for (std::size_t k = 0; k < (*points)->size(); ++k) {
      const Json& p = (**points)[k];
      const std::string pw = Path(Path(Path(rw, "value"), "points"), k);
      if (!p.is_array() || p.size() != 2) {
        return absl::InvalidArgumentError(pw + ": expected [x_percent, y_percent]");
      }
      auto x = json_fields::NumberOf(p[0], pw);
      if (!x.ok()) return x.status();
      auto y = json_fields::NumberOf(p[1], pw);
      if (!y.ok()) return y.status();
      region.polygon.push_back({*x / 100.0 * *w, *y / 100.0 * *h});
    }
    if (region.polygon.size() < 3) {
      return absl::InvalidArgumentError(absl::StrCat(rw,
                                                     ".value.points: expected at least 3 "
                                                     "points, got ",
                                                     region.polygon.size()));
    }
    if (const Json* labels = json_fields::Find(**value, "polygonlabels");
        labels != nullptr && labels->is_array() && !labels->empty() && (*labels)[0].is_string()) {
      region.label = (*labels)[0].get<std::string>();
    }
    auto score = json_fields::OptionalNumber(r, "score", rw);
    if (!score.ok()) return score.status();
    region.score = *score;
    by_id[id] = regions.size();
    regions.push_back(std::move(region));
  }
  for (const auto& [id, heading] : headings) {
    if (const auto it = by_id.find(id); it != by_id.end())
      regions[it->second].heading_deg = heading;
  }
  return regions;
}

// The result list to use for a task, or nullptr.
const Json* ChooseResult(const Json& task, LabelStudioSource source) {
  const Json* chosen = nullptr;
  if (const Json* annotations = json_fields::Find(task, "annotations");
      annotations != nullptr && annotations->is_array()) {
    for (const Json& a : *annotations) {
      const Json* cancelled = json_fields::Find(a, "was_cancelled");
      if (cancelled != nullptr && cancelled->is_boolean() && cancelled->get<bool>()) continue;
      if (const Json* r = json_fields::Find(a, "result"); r != nullptr && r->is_array()) chosen = r;
    }
  }
  if (chosen == nullptr && source == LabelStudioSource::kAnnotationsOrPredictions) {
    if (const Json* predictions = json_fields::Find(task, "predictions");
        predictions != nullptr && predictions->is_array()) {
      for (const Json& p : *predictions) {
        if (const Json* r = json_fields::Find(p, "result"); r != nullptr && r->is_array()) {
          chosen = r;
        }
      }
    }
  }
  return chosen;
}

}  // namespace

absl::StatusOr<AnnotationSet> ParseLabelStudioExport(std::string_view text,
                                                     LabelStudioSource source) {
  auto doc = json_fields::Parse(text, "Label Studio export");
  if (!doc.ok()) return doc.status();
  if (!doc->is_array()) {
    return absl::InvalidArgumentError("Label Studio export: expected a JSON list of tasks");
  }
  AnnotationSet set;
  for (std::size_t i = 0; i < doc->size(); ++i) {
    const Json& task = (*doc)[i];
    const std::string where = Path("tasks", i);
    auto data = json_fields::Object(task, "data", where);
    if (!data.ok()) return data.status();
    FrameAnnotation frame;
    if (const Json* image = json_fields::Find(**data, "image"); image && image->is_string()) {
      frame.image_name = image->get<std::string>();
    }
    if (const Json* fi = json_fields::Find(**data, "frame_index"); fi && fi->is_number_unsigned()) {
      frame.frame_index = fi->get<uint64_t>();
    } else if (auto index = FrameIndexFromName(frame.image_name); index.has_value()) {
      frame.frame_index = *index;
    } else {
      return absl::InvalidArgumentError(absl::StrCat(where, ".data: no frame_index and the image '",
                                                     frame.image_name, "' names no frame"));
    }
    const Json* result = ChooseResult(task, source);
    if (result == nullptr) continue;
    auto regions = RegionsOf(*result, Path(where, "result"), &frame.width, &frame.height);
    if (!regions.ok()) return regions.status();
    frame.regions = *std::move(regions);
    set.frames.push_back(std::move(frame));
  }
  return set;
}

}  // namespace dog::dogctl
