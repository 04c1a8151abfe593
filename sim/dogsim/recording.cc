#include "sim/dogsim/recording.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include "wire/grid_codec.h"

namespace dog::sim {

std::string SerializeDeterministic(const google::protobuf::MessageLite& msg) {
  std::string out;
  {
    google::protobuf::io::StringOutputStream sos(&out);
    google::protobuf::io::CodedOutputStream cos(&sos);
    cos.SetSerializationDeterministic(true);
    msg.SerializeToCodedStream(&cos);
  }
  return out;
}

v1::GroundTruth TruthToProto(const GroundTruthFrame& truth, PlaneDtype heading_dtype) {
  v1::GroundTruth msg;
  msg.set_frame_index(truth.frame_index);
  msg.set_rows(static_cast<uint32_t>(truth.rows));
  msg.set_cols(static_cast<uint32_t>(truth.cols));
  msg.set_cell_class(std::string(truth.cell_class.begin(), truth.cell_class.end()));
  // Heading is FLOAT32 or FLOAT16 on the wire (ground_truth.proto).
  wire::SetPlane(truth.heading,
                 heading_dtype == PlaneDtype::kFloat16 || heading_dtype == PlaneDtype::kUint8
                     ? PlaneDtype::kFloat16
                     : PlaneDtype::kFloat32,
                 msg.mutable_heading());
  for (const TruthObject& o : truth.objects) {
    v1::GroundTruthObject* m = msg.add_objects();
    m->set_id(o.id);
    m->set_object_class(static_cast<v1::ObjectClass>(o.cls));
    m->mutable_pose()->set_x_m(o.pose.position.x());
    m->mutable_pose()->set_y_m(o.pose.position.y());
    m->mutable_pose()->set_yaw_rad(WrapAngle(o.pose.yaw_rad));
    m->set_length_m(static_cast<float>(o.length_m));
    m->set_width_m(static_cast<float>(o.width_m));
    m->mutable_velocity()->set_vx_mps(o.velocity.x());
    m->mutable_velocity()->set_vy_mps(o.velocity.y());
    for (const Vec2& p : o.footprint) {
      v1::Point2D* q = m->add_footprint();
      q->set_x_m(p.x());
      q->set_y_m(p.y());
    }
    m->set_moving(o.moving);
  }
  return msg;
}

absl::StatusOr<SimRecordingWriter> SimRecordingWriter::Create(
    const std::string& path, const std::string& scenario, uint64_t seed,
    std::map<std::string, std::string> parameters, PlaneDtype dtype) {
  if (dtype != PlaneDtype::kFloat32 && dtype != PlaneDtype::kFloat16 &&
      dtype != PlaneDtype::kUint8) {
    return absl::InvalidArgumentError("recording dtype must be FLOAT32, FLOAT16 or UINT8");
  }
  parameters["recording.dtype"] = std::string(DtypeName(dtype));
  absl::StatusOr<io::RecordWriter> w = io::RecordWriter::Create(path);
  if (!w.ok()) return w.status();
  v1::RecordingHeader header;
  header.set_format_version(1);
  header.set_producer(kProducer);
  header.set_scenario(scenario);
  header.set_seed(seed);
  header.set_created_us(0);  // deterministic output; simulation time lives in the frames
  for (const auto& [k, v] : parameters) (*header.mutable_parameters())[k] = v;
  if (absl::Status s = w->Append(io::RecordType::kHeader, SerializeDeterministic(header));
      !s.ok()) {
    return s;
  }
  return SimRecordingWriter(*std::move(w), dtype);
}

absl::Status SimRecordingWriter::AppendFrame(const Grid& grid, const GroundTruthFrame& truth) {
  if (absl::Status s = writer_.Append(io::RecordType::kGrid,
                                      SerializeDeterministic(wire::GridToProto(grid, dtype_)));
      !s.ok()) {
    return s;
  }
  if (absl::Status s = writer_.Append(io::RecordType::kGroundTruth,
                                      SerializeDeterministic(TruthToProto(truth, dtype_)));
      !s.ok()) {
    return s;
  }
  ++frames_;
  return absl::OkStatus();
}

absl::Status SimRecordingWriter::Close() { return writer_.Close(); }

}  // namespace dog::sim
