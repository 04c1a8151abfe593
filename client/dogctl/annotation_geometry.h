// Geometry between server objects, image polygons and label planes (see annotation_model.h for
// the pixel frame).
//   * Export: an object's hull runs through cell centres (dog.v1.DynamicObject.hull, metres); its
//     polygon is the convex hull of the cells' outer corners, i.e. the centre hull grown by half a
//     cell in x and y (Minkowski sum with the cell square). Every cell of the cluster lies
//     strictly inside it, and for one cell it is that cell's square.
//   * Import: a cell belongs to a polygon when its centre lies strictly inside it (even-odd rule;
//     centres on an edge are outside), so rasterising an exported polygon gives back the cells
//     of its hull.
#ifndef DOG_CLIENT_DOGCTL_ANNOTATION_GEOMETRY_H_
#define DOG_CLIENT_DOGCTL_ANNOTATION_GEOMETRY_H_

#include <cstdint>
#include <span>
#include <vector>

#include "client/dogctl/annotation_model.h"
#include "core/grid/grid.h"
#include "core/objects/objects.h"

namespace dog::dogctl {

PixelPoint WorldToPixel(const GridGeometry& geometry, const Point2& world);
Point2 PixelToWorld(const GridGeometry& geometry, const PixelPoint& pixel);

// The outer-corner polygon of a hull of cell centres (world metres): convex, clockwise in image
// coordinates, without repeated vertices. Empty for an empty hull.
std::vector<PixelPoint> CornerPolygon(const GridGeometry& geometry, std::span<const Point2> hull);

// Whether `p` lies strictly inside `polygon` (even-odd rule; points within 1e-9 px of an edge are
// outside).
bool StrictlyInside(std::span<const PixelPoint> polygon, const PixelPoint& p);

// Row-major indices of the cells whose centres lie strictly inside `polygon`, ascending.
std::vector<int> CellsInPolygon(const GridGeometry& geometry, std::span<const PixelPoint> polygon);

// Area (shoelace, absolute) and bounding box [x, y, w, h] of a polygon, for COCO.
double PolygonArea(std::span<const PixelPoint> polygon);
std::vector<double> PolygonBbox(std::span<const PixelPoint> polygon);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_ANNOTATION_GEOMETRY_H_
