// COCO instances JSON (as CVAT imports and exports it, "COCO 1.0"): one image per frame
// (file_name "frame_000042.png", width = cols, height = rows), one category "dynamic" with id 1,
// one annotation per region with its polygon in "segmentation" ([[x1, y1, x2, y2, ...]], pixels),
// "area", "bbox" [x, y, w, h], "iscrowd" 0 and the CVAT attribute dict
// "attributes": {"heading_deg": <integer>, "score": <number>, "occluded": false}.
// The schema is schemas/coco_instances.schema.json.
#ifndef DOG_CLIENT_DOGCTL_COCO_FORMAT_H_
#define DOG_CLIENT_DOGCTL_COCO_FORMAT_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "client/dogctl/annotation_model.h"

namespace dog::dogctl {

// Image ids are frame_index + 1, annotation ids count from 1 (COCO ids start at 1).
std::string ToCocoJson(const AnnotationSet& set);

// Reads a COCO instances file (e.g. corrected in CVAT and exported as COCO 1.0). The frame of an
// image comes from its file_name ("frame_<N>"), else from a "frame_index" member. Annotations of
// categories other than "dynamic" are kept with their category name as label. Every polygon of
// a segmentation becomes one region. INVALID_ARGUMENT naming the field for malformed input, RLE
// (iscrowd) masks, polygons of fewer than 3 points, non-finite coordinates, unknown image or
// category ids and images without a frame index.
absl::StatusOr<AnnotationSet> ParseCocoJson(std::string_view text);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_COCO_FORMAT_H_
