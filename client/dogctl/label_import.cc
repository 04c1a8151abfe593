#include "client/dogctl/label_import.h"

#include <map>
#include <optional>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/dogctl/coco_format.h"
#include "client/dogctl/cvat_format.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/output_files.h"
#include "core/grid/plane_codec.h"
#include "core/io/npy_writer.h"
#include "core/io/record_log.h"
#include "wire/grid_codec.h"

namespace dog::dogctl {

absl::StatusOr<AnnotationSet> ParseAnnotations(std::string_view text, AnnotationFormat format,
                                               LabelStudioSource label_studio_source) {
  if (format == AnnotationFormat::kAuto) {
    const std::size_t first = text.find_first_not_of(" \t\r\n\xef\xbb\xbf");
    const char c = first == std::string_view::npos ? '\0' : text[first];
    format = c == '<'   ? AnnotationFormat::kCvat
             : c == '[' ? AnnotationFormat::kLabelStudio
                        : AnnotationFormat::kCoco;
  }
  switch (format) {
    case AnnotationFormat::kCvat:
      return ParseCvatXml(text);
    case AnnotationFormat::kLabelStudio:
      return ParseLabelStudioExport(text, label_studio_source);
    default:
      return ParseCocoJson(text);
  }
}

namespace {

struct NpyPlanes {
  int rows = 0, cols = 0;
  std::vector<uint8_t> labels;
  std::vector<uint16_t> heading;
  std::vector<int32_t> frames;
};

absl::Status WriteNpyPlanes(const NpyPlanes& p, const std::string& dir) {
  if (absl::Status s = EnsureDirectory(dir); !s.ok()) return s;
  const int64_t n = static_cast<int64_t>(p.frames.size());
  const std::vector<int64_t> shape = {n, p.rows, p.cols};
  if (absl::Status s = io::WriteNpy(JoinPath(dir, "labels.npy"), shape, p.labels); !s.ok()) {
    return s;
  }
  if (absl::Status s = io::WriteNpyFloat16(JoinPath(dir, "heading.npy"), shape, p.heading);
      !s.ok()) {
    return s;
  }
  const std::vector<int64_t> frames_shape = {n};
  return io::WriteNpy(JoinPath(dir, "frame_index.npy"), frames_shape, p.frames);
}

}  // namespace

absl::StatusOr<ImportReport> ImportAnnotations(const AnnotationSet& set,
                                               const ImportSettings& settings) {
  std::map<uint64_t, const FrameAnnotation*> by_frame;
  for (const FrameAnnotation& f : set.frames) {
    if (!by_frame.emplace(f.frame_index, &f).second) {
      return absl::FailedPreconditionError(
          absl::StrCat("two annotations name frame ", f.frame_index, " ('", f.image_name, "')"));
    }
  }
  auto source = FrameSource::Open(settings.recording);
  if (!source.ok()) return source.status();
  std::optional<io::RecordWriter> writer;
  if (!settings.out.empty()) {
    auto created = io::RecordWriter::Create(settings.out);
    if (!created.ok()) return created.status();
    writer = *std::move(created);
    v1::RecordingHeader header;
    if (source->header().has_value()) header = *source->header();
    header.set_producer("dogctl label import");
    (*header.mutable_parameters())["label_import.source"] = settings.recording;
    if (absl::Status s = writer->Append(io::RecordType::kHeader, header.SerializeAsString());
        !s.ok()) {
      return s;
    }
  }
  NpyPlanes npy;
  ImportReport report;
  std::size_t used = 0;
  while (true) {
    auto raw = source->Next();
    if (!raw.ok()) return raw.status();
    if (!raw->has_value()) break;
    const auto it = by_frame.find((*raw)->frame_index);
    if (it == by_frame.end()) {
      ++report.skipped;
      continue;
    }
    ++used;
    const FrameAnnotation& annotation = *it->second;
    const std::string where = absl::StrCat("frame ", annotation.frame_index, ": ");
    auto parsed = ParseFrame(**raw);
    if (!parsed.ok()) return parsed.status();
    auto grid = wire::GridFromProto(parsed->grid);
    if (!grid.ok())
      return absl::Status(grid.status().code(), where + std::string(grid.status().message()));
    if ((annotation.width != 0 && annotation.width != grid->cols()) ||
        (annotation.height != 0 && annotation.height != grid->rows())) {
      return absl::FailedPreconditionError(
          absl::StrCat(where, "image '", annotation.image_name, "' is ", annotation.width, " x ",
                       annotation.height, " px, expected ", grid->cols(), " x ", grid->rows(),
                       " (one pixel per cell)"));
    }
    const v1::GroundTruth truth =
        TruthFromRegions(*grid, annotation.frame_index, annotation.regions, settings.truth);
    report.regions += static_cast<uint64_t>(truth.objects_size());
    if (writer.has_value()) {
      if (absl::Status s = writer->Append(io::RecordType::kGrid, (*raw)->grid_payload); !s.ok()) {
        return s;
      }
      if (absl::Status s = writer->Append(io::RecordType::kGroundTruth, truth.SerializeAsString());
          !s.ok()) {
        return s;
      }
    }
    if (!settings.npy_dir.empty()) {
      if (npy.frames.empty()) {
        npy.rows = grid->rows();
        npy.cols = grid->cols();
      } else if (npy.rows != grid->rows() || npy.cols != grid->cols()) {
        return absl::FailedPreconditionError(
            absl::StrCat(where, "NPY output needs one grid size; this frame is ", grid->rows(),
                         " x ", grid->cols()));
      }
      npy.labels.insert(npy.labels.end(), truth.cell_class().begin(), truth.cell_class().end());
      std::vector<float> heading(grid->cell_count());
      if (absl::Status s = DecodePlane(wire::ViewOf(truth.heading()), "heading", heading);
          !s.ok()) {
        return s;
      }
      for (float h : heading) npy.heading.push_back(FloatToHalf(h));
      npy.frames.push_back(static_cast<int32_t>(annotation.frame_index));
    }
    ++report.frames;
  }
  if (used != by_frame.size()) {
    return absl::FailedPreconditionError(
        absl::StrCat("annotations name frames the recording ", settings.recording,
                     " does not have (it has ", used + report.skipped,
                     " frames; the highest annotated frame is ", by_frame.rbegin()->first, ")"));
  }
  if (writer.has_value()) {
    if (absl::Status s = writer->Close(); !s.ok()) return s;
  }
  if (!settings.npy_dir.empty()) {
    if (absl::Status s = WriteNpyPlanes(npy, settings.npy_dir); !s.ok()) return s;
  }
  return report;
}

}  // namespace dog::dogctl
