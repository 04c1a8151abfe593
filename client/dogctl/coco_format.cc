#include "client/dogctl/coco_format.h"

#include <cmath>
#include <map>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "client/dogctl/annotation_geometry.h"
#include "client/dogctl/json_fields.h"

namespace dog::dogctl {

using json_fields::Json;
using json_fields::Path;

std::string ToCocoJson(const AnnotationSet& set) {
  Json images = Json::array(), annotations = Json::array();
  int64_t next_id = 1;
  for (const FrameAnnotation& frame : set.frames) {
    const int64_t image_id = static_cast<int64_t>(frame.frame_index) + 1;
    images.push_back({{"id", image_id},
                      {"file_name", frame.image_name},
                      {"width", frame.width},
                      {"height", frame.height},
                      {"frame_index", frame.frame_index}});
    for (const Region& region : frame.regions) {
      Json flat = Json::array();
      for (const PixelPoint& p : region.polygon) {
        flat.push_back(p.x);
        flat.push_back(p.y);
      }
      Json attributes = {{"occluded", false}};
      if (region.heading_deg.has_value()) attributes["heading_deg"] = *region.heading_deg;
      if (region.score.has_value()) attributes["score"] = *region.score;
      annotations.push_back({{"id", next_id++},
                             {"image_id", image_id},
                             {"category_id", 1},
                             {"segmentation", Json::array({flat})},
                             {"area", PolygonArea(region.polygon)},
                             {"bbox", PolygonBbox(region.polygon)},
                             {"iscrowd", 0},
                             {"attributes", attributes}});
    }
  }
  const Json doc = {
      {"info",
       {{"description", "dogctl label pre-annotations of " + set.recording},
        {"version", "1.0"},
        {"contributor", set.model_version}}},
      {"licenses", Json::array()},
      {"categories", Json::array({{{"id", 1}, {"name", kDynamicLabel}, {"supercategory", ""}}})},
      {"images", images},
      {"annotations", annotations}};
  return doc.dump(1) + "\n";
}

namespace {

absl::StatusOr<std::vector<PixelPoint>> PolygonFromFlat(const Json& flat,
                                                        const std::string& where) {
  if (!flat.is_array()) return absl::InvalidArgumentError(where + ": expected an array");
  if (flat.size() % 2 != 0 || flat.size() < 6) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": expected an even number (>= 6) of coordinates, got ", flat.size()));
  }
  std::vector<PixelPoint> polygon;
  for (std::size_t i = 0; i < flat.size(); i += 2) {
    auto x = json_fields::NumberOf(flat[i], Path(where, i));
    if (!x.ok()) return x.status();
    auto y = json_fields::NumberOf(flat[i + 1], Path(where, i + 1));
    if (!y.ok()) return y.status();
    polygon.push_back({*x, *y});
  }
  return polygon;
}

}  // namespace

absl::StatusOr<AnnotationSet> ParseCocoJson(std::string_view text) {
  auto doc = json_fields::Parse(text, "COCO file");
  if (!doc.ok()) return doc.status();
  if (!doc->is_object()) return absl::InvalidArgumentError("COCO file: expected a JSON object");
  AnnotationSet set;
  std::map<int64_t, std::string> categories;
  auto cats = json_fields::Array(*doc, "categories", "");
  if (!cats.ok()) return cats.status();
  for (std::size_t i = 0; i < (*cats)->size(); ++i) {
    const std::string where = Path("categories", i);
    auto id = json_fields::Integer((**cats)[i], "id", where);
    if (!id.ok()) return id.status();
    auto name = json_fields::String((**cats)[i], "name", where);
    if (!name.ok()) return name.status();
    categories[*id] = *name;
  }
  auto images = json_fields::Array(*doc, "images", "");
  if (!images.ok()) return images.status();
  std::map<int64_t, std::size_t> frame_of_image;  // image id -> index into set.frames
  for (std::size_t i = 0; i < (*images)->size(); ++i) {
    const Json& image = (**images)[i];
    const std::string where = Path("images", i);
    auto id = json_fields::Integer(image, "id", where);
    if (!id.ok()) return id.status();
    auto file_name = json_fields::String(image, "file_name", where);
    if (!file_name.ok()) return file_name.status();
    auto width = json_fields::Integer(image, "width", where);
    if (!width.ok()) return width.status();
    auto height = json_fields::Integer(image, "height", where);
    if (!height.ok()) return height.status();
    FrameAnnotation frame;
    frame.image_name = *file_name;
    frame.width = static_cast<int>(std::clamp<int64_t>(*width, 0, 1 << 20));
    frame.height = static_cast<int>(std::clamp<int64_t>(*height, 0, 1 << 20));
    std::optional<uint64_t> index = FrameIndexFromName(*file_name);
    if (!index.has_value()) {
      const Json* fi = json_fields::Find(image, "frame_index");
      if (fi == nullptr || !fi->is_number_unsigned()) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ".file_name: '", *file_name,
                         "' names no frame (expected frame_<N>.png) and there is no frame_index"));
      }
      index = fi->get<uint64_t>();
    }
    frame.frame_index = *index;
    if (!frame_of_image.emplace(*id, set.frames.size()).second) {
      return absl::InvalidArgumentError(absl::StrCat(where, ".id: duplicate image id ", *id));
    }
    set.frames.push_back(std::move(frame));
  }
  auto annotations = json_fields::Array(*doc, "annotations", "");
  if (!annotations.ok()) return annotations.status();
  for (std::size_t i = 0; i < (*annotations)->size(); ++i) {
    const Json& a = (**annotations)[i];
    const std::string where = Path("annotations", i);
    auto image_id = json_fields::Integer(a, "image_id", where);
    if (!image_id.ok()) return image_id.status();
    const auto frame = frame_of_image.find(*image_id);
    if (frame == frame_of_image.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".image_id: no image with id ", *image_id));
    }
    auto category_id = json_fields::Integer(a, "category_id", where);
    if (!category_id.ok()) return category_id.status();
    const auto category = categories.find(*category_id);
    if (category == categories.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".category_id: no category with id ", *category_id));
    }
    if (const Json* crowd = json_fields::Find(a, "iscrowd");
        crowd != nullptr && crowd->is_number() && crowd->get<double>() != 0) {
      return absl::InvalidArgumentError(where +
                                        ".iscrowd: RLE masks are not supported; export polygons");
    }
    auto segmentation = json_fields::Array(a, "segmentation", where);
    if (!segmentation.ok()) return segmentation.status();
    Region base;
    base.label = category->second;
    if (const Json* attributes = json_fields::Find(a, "attributes"); attributes != nullptr) {
      const std::string at = Path(where, "attributes");
      auto heading = json_fields::OptionalNumber(*attributes, "heading_deg", at);
      if (!heading.ok()) return heading.status();
      if (heading->has_value()) {
        base.heading_deg = HeadingDegrees(**heading * std::numbers::pi / 180.0);
      }
      auto score = json_fields::OptionalNumber(*attributes, "score", at);
      if (!score.ok()) return score.status();
      base.score = *score;
    }
    for (std::size_t k = 0; k < (*segmentation)->size(); ++k) {
      auto polygon = PolygonFromFlat((**segmentation)[k], Path(Path(where, "segmentation"), k));
      if (!polygon.ok()) return polygon.status();
      Region region = base;
      region.polygon = *std::move(polygon);
      set.frames[frame->second].regions.push_back(std::move(region));
    }
  }
  return set;
}

}  // namespace dog::dogctl
