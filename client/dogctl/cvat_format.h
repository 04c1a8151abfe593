// CVAT for images 1.1 XML: <annotations><version>1.1</version><meta><task>... with the label
// "dynamic" and its attributes (heading_deg: number -180..180 step 1; score: text)</task></meta>,
// then one <image id name width height> per frame with one <polygon label points="x1,y1;x2,y2;..."
// occluded="0" source="auto|manual" z_order="0"> per region, each with <attribute name=...>
// children.
#ifndef DOG_CLIENT_DOGCTL_CVAT_FORMAT_H_
#define DOG_CLIENT_DOGCTL_CVAT_FORMAT_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "client/dogctl/annotation_model.h"

namespace dog::dogctl {

// Image ids are 0-based positions in `set.frames` (as CVAT numbers them).
std::string ToCvatXml(const AnnotationSet& set);

// Reads a CVAT for images 1.1 file. The frame of an image comes from its name ("frame_<N>").
// Polygons and polylines' siblings other than <polygon> (boxes, points, ...) are ignored; a
// polygon must have at least 3 finite points. INVALID_ARGUMENT naming the element (image index,
// polygon index, attribute) for malformed input; XML syntax errors carry tinyxml2's message and
// line. Nesting deeper than tinyxml2's limit is refused by the parser.
absl::StatusOr<AnnotationSet> ParseCvatXml(std::string_view text);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_CVAT_FORMAT_H_
