#include "client/dogctl/label_runner.h"

#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/dogctl/annotation_geometry.h"
#include "client/dogctl/dog_render.h"
#include "client/dogctl/label_truth.h"
#include "client/dogctl/output_files.h"
#include "core/io/record_log.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace dog::dogctl {
namespace {

v1::InferenceRequest MakeLabelRequest(v1::DogGrid grid, const LabelSettings& s) {
  v1::InferenceRequest request;
  *request.mutable_grid() = std::move(grid);
  request.set_model_name(s.model_name);
  request.set_omit_probability(true);
  request.mutable_clustering()->set_eps_cells(s.clustering.eps_cells);
  request.mutable_clustering()->set_min_pts(static_cast<uint32_t>(s.clustering.min_pts));
  if (s.occupancy_threshold)
    request.mutable_baseline()->set_occupancy_threshold(*s.occupancy_threshold);
  if (s.mahalanobis_threshold) {
    request.mutable_baseline()->set_mahalanobis_threshold(*s.mahalanobis_threshold);
  }
  if (s.decision_threshold) request.set_decision_threshold(*s.decision_threshold);
  return request;
}

absl::Status WriteFramePng(const Grid& grid, const std::string& path) {
  render::RenderOptions options;
  options.scale = 1;
  options.legend = false;  // the wheel would hide cells; one pixel is one cell
  auto image = render::RenderDog(grid, options);
  if (!image.ok()) return image.status();
  return render::WritePng(*image, path);
}

// --auto: re-clusters the response's labels with the same parameters as the server, drops
// clusters by the filter and returns the objects kept (ids as the server's) plus the record.
absl::StatusOr<std::vector<int>> AutoFilterFrame(const Grid& grid,
                                                 const v1::InferenceResponse& response,
                                                 const LabelSettings& s, uint64_t frame_index,
                                                 LabelReport& report, io::RecordWriter* writer) {
  auto labels = wire::LabelsFromResponse(response);
  if (!labels.ok()) return labels.status();
  auto ids = ClusterDynamicCells(grid.geometry(), *labels, s.clustering);
  if (!ids.ok()) return ids.status();
  std::vector<DynamicObject> objects = ExtractObjects(grid, *ids);
  if (objects.size() != static_cast<std::size_t>(response.objects_size())) {
    return absl::InternalError(absl::StrCat("the server returned ", response.objects_size(),
                                            " objects, client-side clustering of its labels ",
                                            objects.size(), " (clustering parameters differ)"));
  }
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const v1::DynamicObject& o = response.objects(static_cast<int>(k));
    if (o.has_heading_cnn_rad()) objects[k].heading_cnn_rad = o.heading_cnn_rad();
  }
  const std::vector<ClusterStats> stats = ClusterStatistics(grid, *ids, *s.auto_filter);
  SuppressClusters(stats, *ids, *labels);
  std::vector<int> kept;
  for (const ClusterStats& c : stats) {
    if (c.kept) {
      kept.push_back(static_cast<int>(c.id) - 1);
    } else {
      ++report.suppressed;
    }
  }
  if (writer != nullptr) {
    const v1::GroundTruth truth = TruthFromLabels(grid, frame_index, *labels, *ids, objects);
    if (absl::Status st = writer->Append(io::RecordType::kGroundTruth, truth.SerializeAsString());
        !st.ok()) {
      return st;
    }
  }
  return kept;
}

}  // namespace

Region RegionFromObject(const GridGeometry& geometry, const v1::DynamicObject& object,
                        HeadingSource source) {
  Region region;
  std::vector<Point2> hull;
  for (const v1::Point2D& p : object.hull()) hull.push_back({p.x_m(), p.y_m()});
  region.polygon = CornerPolygon(geometry, hull);
  std::optional<double> heading;
  if (source != HeadingSource::kVelocity && object.has_heading_cnn_rad()) {
    heading = object.heading_cnn_rad();
  } else if (source != HeadingSource::kCnn) {
    heading = object.heading_velocity_rad();
  }
  if (heading.has_value()) region.heading_deg = HeadingDegrees(*heading);
  region.score = object.score();
  return region;
}

absl::Status RunLabelling(const client::DogClient& client, FrameSource& source,
                          const LabelSettings& settings, AnnotationSet& out, LabelReport& report,
                          ProgressReporter& progress) {
  if (absl::Status s = EnsureDirectory(settings.images_dir); !s.ok()) return s;
  std::optional<io::RecordWriter> writer;
  if (settings.auto_filter.has_value() && !settings.auto_out.empty()) {
    auto created = io::RecordWriter::Create(settings.auto_out);
    if (!created.ok()) return created.status();
    writer = *std::move(created);
    v1::RecordingHeader header;
    if (source.header().has_value()) header = *source.header();
    header.set_producer("dogctl label --auto");
    (*header.mutable_parameters())["label.task"] = v1::Task_Name(settings.task);
    if (absl::Status s = writer->Append(io::RecordType::kHeader, header.SerializeAsString());
        !s.ok()) {
      return s;
    }
  }
  uint64_t seen = 0;
  while (true) {
    auto raw = source.Next();
    if (!raw.ok()) return raw.status();
    if (!raw->has_value()) break;
    progress.Update(++seen);
    const RawFrame& frame = **raw;
    if (frame.frame_index % settings.every != 0) continue;
    const std::string where = absl::StrCat("frame ", frame.frame_index, ": ");
    v1::DogGrid grid_msg;
    if (!grid_msg.ParseFromString(frame.grid_payload)) {
      return absl::DataLossError(where + "grid record does not parse");
    }
    auto grid = wire::GridFromProto(grid_msg);
    if (!grid.ok())
      return absl::Status(grid.status().code(), where + std::string(grid.status().message()));
    auto response = client.Run(settings.task, MakeLabelRequest(std::move(grid_msg), settings));
    if (!response.ok()) {
      return absl::Status(response.status().code(),
                          where + std::string(response.status().message()));
    }
    report.model_version = absl::StrCat(response->model_name(), ":", response->model_version());
    std::vector<int> kept;
    if (settings.auto_filter.has_value()) {
      if (writer.has_value()) {
        if (absl::Status s = writer->Append(io::RecordType::kGrid, frame.grid_payload); !s.ok()) {
          return s;
        }
      }
      auto filtered = AutoFilterFrame(*grid, *response, settings, frame.frame_index, report,
                                      writer.has_value() ? &*writer : nullptr);
      if (!filtered.ok()) {
        return absl::Status(filtered.status().code(),
                            where + std::string(filtered.status().message()));
      }
      kept = *std::move(filtered);
    } else {
      for (int k = 0; k < response->objects_size(); ++k) kept.push_back(k);
    }
    FrameAnnotation annotation;
    annotation.frame_index = frame.frame_index;
    annotation.image_name = FrameImageName(frame.frame_index);
    annotation.width = grid->cols();
    annotation.height = grid->rows();
    for (int k : kept) {
      annotation.regions.push_back(
          RegionFromObject(grid->geometry(), response->objects(k), settings.heading));
    }
    report.objects += annotation.regions.size();
    if (absl::Status s = WriteFramePng(*grid, JoinPath(settings.images_dir, annotation.image_name));
        !s.ok()) {
      return s;
    }
    out.frames.push_back(std::move(annotation));
    ++report.frames;
  }
  out.model_version = report.model_version;
  if (writer.has_value()) return writer->Close();
  return absl::OkStatus();
}

}  // namespace dog::dogctl
