// Convex hull of a set of grid cells' centres in world metres (thesis §4.1.2: the hull of each
// cluster). Stateless and thread-safe.
#ifndef DOG_CORE_OBJECTS_HULL_H_
#define DOG_CORE_OBJECTS_HULL_H_

#include <span>
#include <vector>

#include "core/grid/grid.h"
#include "core/objects/objects.h"

namespace dog {

// Hull of the centres of `cells` (row-major indices into `geometry`, each in range), world
// metres, counter-clockwise in world coordinates (x right, y up), without collinear or repeated
// vertices, starting at the vertex with the smallest x (then smallest y). One vertex for a single
// cell, the two end cells for cells on one line, none for no cells. Computed by cv::convexHull
// on the integer (col, row) lattice, so the result is exact up to the final conversion to metres;
// only each row's two outermost cells go into it (O(cells + rows spanned) before the hull).
std::vector<Point2> CellHullWorld(const GridGeometry& geometry, std::span<const int> cells);

}  // namespace dog

#endif  // DOG_CORE_OBJECTS_HULL_H_
