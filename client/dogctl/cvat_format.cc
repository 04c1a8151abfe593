#include "client/dogctl/cvat_format.h"

#include <cmath>
#include <numbers>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "tinyxml2.h"

namespace dog::dogctl {
namespace {

using tinyxml2::XMLDocument;
using tinyxml2::XMLElement;
using tinyxml2::XMLPrinter;

XMLElement* Child(XMLDocument& doc, XMLElement* parent, const char* name,
                  const std::string& text = "") {
  XMLElement* e = doc.NewElement(name);
  if (!text.empty()) e->SetText(text.c_str());
  parent->InsertEndChild(e);
  return e;
}

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", v);
  return buf;
}

void AddAttributeSpec(XMLDocument& doc, XMLElement* attributes, const char* name,
                      const char* input_type, const char* default_value, const char* values) {
  XMLElement* a = Child(doc, attributes, "attribute");
  Child(doc, a, "name", name);
  Child(doc, a, "mutable", "False");
  Child(doc, a, "input_type", input_type);
  Child(doc, a, "default_value", default_value);
  Child(doc, a, "values", values);
}

}  // namespace

std::string ToCvatXml(const AnnotationSet& set) {
  XMLDocument doc;
  doc.InsertEndChild(doc.NewDeclaration("xml version=\"1.0\" encoding=\"utf-8\""));
  XMLElement* root = doc.NewElement("annotations");
  doc.InsertEndChild(root);
  Child(doc, root, "version", "1.1");
  XMLElement* task = Child(doc, Child(doc, root, "meta"), "task");
  Child(doc, task, "name", set.recording.empty() ? "dogctl label" : set.recording);
  Child(doc, task, "size", absl::StrCat(set.frames.size()));
  Child(doc, task, "mode", "annotation");
  Child(doc, task, "overlap", "0");
  XMLElement* label = Child(doc, Child(doc, task, "labels"), "label");
  Child(doc, label, "name", kDynamicLabel);
  Child(doc, label, "type", "polygon");
  XMLElement* attributes = Child(doc, label, "attributes");
  AddAttributeSpec(doc, attributes, "heading_deg", "number", "0", "-180;180;1");
  AddAttributeSpec(doc, attributes, "score", "text", "", "");
  for (std::size_t i = 0; i < set.frames.size(); ++i) {
    const FrameAnnotation& frame = set.frames[i];
    XMLElement* image = Child(doc, root, "image");
    image->SetAttribute("id", static_cast<int64_t>(i));
    image->SetAttribute("name", frame.image_name.c_str());
    image->SetAttribute("width", frame.width);
    image->SetAttribute("height", frame.height);
    for (const Region& region : frame.regions) {
      XMLElement* polygon = Child(doc, image, "polygon");
      polygon->SetAttribute("label", region.label.c_str());
      polygon->SetAttribute("source", "auto");
      polygon->SetAttribute("occluded", 0);
      std::string points;
      for (const PixelPoint& p : region.polygon) {
        absl::StrAppend(&points, points.empty() ? "" : ";", FormatNumber(p.x), ",",
                        FormatNumber(p.y));
      }
      polygon->SetAttribute("points", points.c_str());
      polygon->SetAttribute("z_order", 0);
      if (region.heading_deg.has_value()) {
        XMLElement* a = Child(doc, polygon, "attribute", absl::StrCat(*region.heading_deg));
        a->SetAttribute("name", "heading_deg");
      }
      if (region.score.has_value()) {
        XMLElement* a = Child(doc, polygon, "attribute", absl::StrFormat("%.4f", *region.score));
        a->SetAttribute("name", "score");
      }
    }
  }
  XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

namespace {

absl::StatusOr<std::vector<PixelPoint>> ParsePoints(const char* text, const std::string& where) {
  std::vector<PixelPoint> points;
  for (absl::string_view pair : absl::StrSplit(text, ';', absl::SkipWhitespace())) {
    std::vector<absl::string_view> xy = absl::StrSplit(pair, ',');
    double x = 0, y = 0;
    if (xy.size() != 2 || !absl::SimpleAtod(absl::StripAsciiWhitespace(xy[0]), &x) ||
        !absl::SimpleAtod(absl::StripAsciiWhitespace(xy[1]), &y) || !std::isfinite(x) ||
        !std::isfinite(y)) {
      return absl::InvalidArgumentError(absl::StrCat(where,
                                                     ".points: expected 'x,y;x,y;...' with "
                                                     "finite numbers, got '",
                                                     std::string(pair), "'"));
    }
    points.push_back({x, y});
  }
  if (points.size() < 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ".points: expected at least 3 points, got ", points.size()));
  }
  return points;
}

absl::Status ReadAttribute(const XMLElement* a, const std::string& where, Region& region) {
  const char* name = a->Attribute("name");
  const char* text = a->GetText() != nullptr ? a->GetText() : "";
  if (name == nullptr) return absl::InvalidArgumentError(where + ": attribute without a name");
  const std::string_view n(name);
  if (n != "heading_deg" && n != "score") return absl::OkStatus();
  double value = 0;
  const absl::string_view stripped = absl::StripAsciiWhitespace(text);
  if (stripped.empty()) return absl::OkStatus();
  if (!absl::SimpleAtod(stripped, &value) || !std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat(where, ".attribute[", std::string(n),
                                                   "]: expected a number, got '", text, "'"));
  }
  if (n == "heading_deg") {
    region.heading_deg = HeadingDegrees(value * std::numbers::pi / 180.0);
  } else {
    region.score = value;
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<AnnotationSet> ParseCvatXml(std::string_view text) {
  XMLDocument doc;
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    return absl::InvalidArgumentError(absl::StrCat("CVAT XML: ", doc.ErrorStr()));
  }
  const XMLElement* root = doc.FirstChildElement("annotations");
  if (root == nullptr) {
    return absl::InvalidArgumentError("CVAT XML: expected an <annotations> root element");
  }
  AnnotationSet set;
  int image_index = 0;
  for (const XMLElement* image = root->FirstChildElement("image"); image != nullptr;
       image = image->NextSiblingElement("image"), ++image_index) {
    const std::string where = absl::StrCat("annotations.image[", image_index, "]");
    const char* name = image->Attribute("name");
    if (name == nullptr) return absl::InvalidArgumentError(where + ": missing attribute 'name'");
    FrameAnnotation frame;
    frame.image_name = name;
    const std::optional<uint64_t> index = FrameIndexFromName(name);
    if (!index.has_value()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".name: '", name, "' names no frame (expected frame_<N>.png)"));
    }
    frame.frame_index = *index;
    frame.width = image->IntAttribute("width", 0);
    frame.height = image->IntAttribute("height", 0);
    int polygon_index = 0;
    for (const XMLElement* polygon = image->FirstChildElement("polygon"); polygon != nullptr;
         polygon = polygon->NextSiblingElement("polygon"), ++polygon_index) {
      const std::string pw = absl::StrCat(where, ".polygon[", polygon_index, "]");
      const char* label = polygon->Attribute("label");
      const char* points = polygon->Attribute("points");
      if (label == nullptr || points == nullptr) {
        return absl::InvalidArgumentError(pw + ": expected attributes 'label' and 'points'");
      }
      Region region;
      region.label = label;
      auto parsed = ParsePoints(points, pw);
      if (!parsed.ok()) return parsed.status();
      region.polygon = *std::move(parsed);
      for (const XMLElement* a = polygon->FirstChildElement("attribute"); a != nullptr;
           a = a->NextSiblingElement("attribute")) {
        if (absl::Status s = ReadAttribute(a, pw, region); !s.ok()) return s;
      }
      frame.regions.push_back(std::move(region));
    }
    set.frames.push_back(std::move(frame));
  }
  return set;
}

}  // namespace dog::dogctl
