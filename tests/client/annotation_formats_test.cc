// Exporters and importers of dogctl label: golden structure, round trips (export -> import gives
// the same polygons and headings, for COCO, CVAT XML and Label Studio), rasterisation of exported
// polygons back to the cluster's cells, malformed input with field-naming errors.
#include <string>
#include <vector>

#include "client/dogctl/annotation_geometry.h"
#include "client/dogctl/annotation_model.h"
#include "client/dogctl/coco_format.h"
#include "client/dogctl/cvat_format.h"
#include "client/dogctl/label_import.h"
#include "client/dogctl/labelstudio_format.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

using ::testing::HasSubstr;

AnnotationSet SampleSet() {
  AnnotationSet set;
  set.recording = "r.dogrec";
  set.model_version = "nuss_baseline:1";
  FrameAnnotation a;
  a.frame_index = 7;
  a.image_name = FrameImageName(7);
  a.width = 80;
  a.height = 64;
  Region r1;
  r1.polygon = {{25, 17}, {33, 17}, {33, 14}, {25, 14}};
  r1.heading_deg = 180;
  r1.score = 0.75;
  Region r2;
  r2.polygon = {{10, 10}, {14, 12}, {11, 16}};
  r2.heading_deg = -90;
  r2.score = 1.0;
  a.regions = {r1, r2};
  FrameAnnotation b;
  b.frame_index = 8;
  b.image_name = FrameImageName(8);
  b.width = 80;
  b.height = 64;
  set.frames = {a, b};
  return set;
}

void ExpectSameRegions(const AnnotationSet& got, const AnnotationSet& want) {
  ASSERT_EQ(got.frames.size(), want.frames.size());
  for (std::size_t f = 0; f < want.frames.size(); ++f) {
    EXPECT_EQ(got.frames[f].frame_index, want.frames[f].frame_index);
    ASSERT_EQ(got.frames[f].regions.size(), want.frames[f].regions.size());
    for (std::size_t k = 0; k < want.frames[f].regions.size(); ++k) {
      const Region& g = got.frames[f].regions[k];
      const Region& w = want.frames[f].regions[k];
      EXPECT_EQ(g.label, w.label);
      EXPECT_EQ(g.heading_deg, w.heading_deg);
      ASSERT_EQ(g.polygon.size(), w.polygon.size());
      for (std::size_t i = 0; i < w.polygon.size(); ++i) {
        EXPECT_NEAR(g.polygon[i].x, w.polygon[i].x, 1e-9);
        EXPECT_NEAR(g.polygon[i].y, w.polygon[i].y, 1e-9);
      }
      ASSERT_TRUE(g.score.has_value());
      EXPECT_NEAR(*g.score, *w.score, 1e-4);
    }
  }
}

TEST(AnnotationFormatsTest, CocoRoundTrip) {
  const AnnotationSet set = SampleSet();
  const std::string text = ToCocoJson(set);
  EXPECT_THAT(text, HasSubstr("\"categories\""));
  EXPECT_THAT(text, HasSubstr("\"file_name\": \"frame_000007.png\""));
  auto back = ParseCocoJson(text);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameRegions(*back, set);
  EXPECT_EQ(back->frames[0].width, 80);
}

TEST(AnnotationFormatsTest, CvatRoundTrip) {
  const AnnotationSet set = SampleSet();
  const std::string text = ToCvatXml(set);
  EXPECT_THAT(text, HasSubstr("<version>1.1</version>"));
  EXPECT_THAT(text, HasSubstr("points=\"25.00,17.00;33.00,17.00;33.00,14.00;25.00,14.00\""));
  auto back = ParseCvatXml(text);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameRegions(*back, set);
}

TEST(AnnotationFormatsTest, LabelStudioRoundTripViaPredictionsAndAnnotations) {
  const AnnotationSet set = SampleSet();
  const std::string tasks = ToLabelStudioTasks(set, "/data/local-files/?d=images/");
  EXPECT_THAT(tasks, HasSubstr("\"polygonlabels\""));
  EXPECT_THAT(tasks, HasSubstr("\"model_version\": \"nuss_baseline:1\""));
  // Pre-annotations only: nothing without --use-predictions.
  auto none = ParseLabelStudioExport(tasks, LabelStudioSource::kAnnotations);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_TRUE(none->frames.empty());
  auto back = ParseLabelStudioExport(tasks, LabelStudioSource::kAnnotationsOrPredictions);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameRegions(*back, set);
  // An export where a human accepted the predictions: the same result under "annotations".
  std::string exported = tasks;
  for (std::size_t at = 0; (at = exported.find("\"predictions\"", at)) != std::string::npos;) {
    exported.replace(at, 13, "\"annotations\"");
  }
  auto annotated = ParseLabelStudioExport(exported, LabelStudioSource::kAnnotations);
  ASSERT_TRUE(annotated.ok()) << annotated.status();
  ExpectSameRegions(*annotated, set);
  EXPECT_THAT(LabelStudioConfigXml(), HasSubstr("perRegion=\"true\""));
}

TEST(AnnotationFormatsTest, AutoDetectsTheFormat) {
  const AnnotationSet set = SampleSet();
  for (const std::string& text : {ToCocoJson(set), ToCvatXml(set)}) {
    auto back = ParseAnnotations(text, AnnotationFormat::kAuto, LabelStudioSource::kAnnotations);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->frames.size(), 2u);
  }
}

TEST(AnnotationFormatsTest, MalformedInputNamesTheField) {
  auto bad_json = ParseCocoJson("{\"images\": [");
  EXPECT_THAT(bad_json.status().message(), HasSubstr("not valid JSON"));
  auto no_cat = ParseCocoJson(R"({"images": [], "annotations": []})");
  EXPECT_THAT(no_cat.status().message(), HasSubstr("categories: expected an array"));
  auto short_poly = ParseCocoJson(
      R"({"categories": [{"id": 1, "name": "dynamic"}],
          "images": [{"id": 1, "file_name": "frame_000001.png", "width": 4, "height": 4}],
          "annotations": [{"image_id": 1, "category_id": 1, "segmentation": [[1, 1, 2, 2]]}]})");
  EXPECT_THAT(short_poly.status().message(),
              HasSubstr("annotations[0].segmentation[0]: expected an even number (>= 6)"));
  auto crowd = ParseCocoJson(
      R"({"categories": [{"id": 1, "name": "dynamic"}],
          "images": [{"id": 1, "file_name": "x.png", "width": 4, "height": 4}],
          "annotations": []})");
  EXPECT_THAT(crowd.status().message(), HasSubstr("names no frame"));
  auto xml = ParseCvatXml(
      "<annotations><image name=\"frame_000001.png\"><polygon label=\"dynamic\""
      " points=\"1,1;nan,2;3,3\"/></image></annotations>");
  EXPECT_THAT(xml.status().message(), HasSubstr("annotations.image[0].polygon[0].points"));
  auto broken = ParseCvatXml("<annotations><image>");
  EXPECT_EQ(broken.status().code(), absl::StatusCode::kInvalidArgument);
  auto ls = ParseLabelStudioExport("{}", LabelStudioSource::kAnnotations);
  EXPECT_THAT(ls.status().message(), HasSubstr("expected a JSON list of tasks"));
}

TEST(AnnotationGeometryTest, CornerPolygonRasterisesToTheClusterCells) {
  GridGeometry g{20, 30, 0.5f, -7.5, 5.0};
  // Cells of an L-shaped cluster: its hull of centres covers one extra cell.
  const std::vector<int> cells = {2 * 30 + 3, 2 * 30 + 4, 2 * 30 + 5, 3 * 30 + 3, 4 * 30 + 3};
  std::vector<Point2> hull;
  for (int i : {2 * 30 + 3, 2 * 30 + 5, 4 * 30 + 3}) {
    hull.push_back({g.CellCenterX(i % 30), g.CellCenterY(i / 30)});
  }
  const std::vector<PixelPoint> polygon = CornerPolygon(g, hull);
  const std::vector<int> inside = CellsInPolygon(g, polygon);
  for (int c : cells) EXPECT_NE(std::find(inside.begin(), inside.end(), c), inside.end()) << c;
  // The hull's cells: the L plus the cell (3, 4) on its diagonal.
  EXPECT_THAT(inside, ::testing::ElementsAre(63, 64, 65, 93, 94, 123));
  // One cell: its own square.
  const std::vector<PixelPoint> one = CornerPolygon(g, std::vector<Point2>{hull[0]});
  EXPECT_EQ(one.size(), 4u);
  EXPECT_DOUBLE_EQ(PolygonArea(one), 1.0);
  EXPECT_THAT(CellsInPolygon(g, one), ::testing::ElementsAre(63));
}

TEST(AnnotationModelTest, FrameNamesAndHeadings) {
  EXPECT_EQ(FrameImageName(42), "frame_000042.png");
  EXPECT_EQ(FrameIndexFromName("/data/upload/3/8f2a1c-frame_000042.png"), 42u);
  EXPECT_FALSE(FrameIndexFromName("image.png").has_value());
  EXPECT_EQ(HeadingDegrees(M_PI), 180);
  EXPECT_EQ(HeadingDegrees(-M_PI), 180);
  EXPECT_EQ(HeadingDegrees(-M_PI / 2), -90);
  EXPECT_EQ(HeadingDegrees(0.4 * M_PI / 180), 0);
}

}  // namespace
}  // namespace dog::dogctl
