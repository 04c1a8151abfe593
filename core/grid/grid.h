// In-memory dynamic occupancy grid (DOG) frame: geometry, time, ego pose and seven float32
// channel planes (DESIGN §4). Value type; copying copies the planes.
//
// Grid frame: row-major, column index grows with world +x, row index grows with world -y (row 0
// is the top edge). Cell (r, c) has its centre at
//   x = origin_x_m + (c + 0.5) * cell_size_m,  y = origin_y_m - (r + 0.5) * cell_size_m.
#ifndef DOG_CORE_GRID_GRID_H_
#define DOG_CORE_GRID_GRID_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/plane_codec.h"

namespace dog {

// The channels of a DOG cell, in wire order (dog.v1.DogGrid fields 10..16).
enum class Channel : int {
  kOccMass = 0,  // m(O), Dempster-Shafer occupied mass, [0, 1]
  kFreeMass,     // m(F), Dempster-Shafer free mass, [0, 1], m(O) + m(F) <= 1
  kVelX,         // mean particle velocity along world x, m/s
  kVelY,         // mean particle velocity along world y, m/s
  kVarVx,        // variance of particle velocity along x, (m/s)^2, >= 0
  kVarVy,        // variance of particle velocity along y, (m/s)^2, >= 0
  kCovVxy,       // covariance of particle velocities x/y, (m/s)^2
};
inline constexpr int kNumChannels = 7;

// Wire/field name of a channel, e.g. "occ_mass" (used in error messages).
std::string_view ChannelName(Channel channel);

// Largest accepted rows or cols (keeps one plane under 64 MiB of float32).
inline constexpr int kMaxGridDim = 4096;

struct EgoPose {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

struct GridGeometry {
  int rows = 0;
  int cols = 0;
  float cell_size_m = 0.15f;
  // World position of the outer top-left corner of cell (0, 0), metres.
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;

  std::size_t cell_count() const { return static_cast<std::size_t>(rows) * cols; }
  // World coordinates of the centre of cell (row, col), metres.
  double CellCenterX(double col) const { return origin_x_m + (col + 0.5) * cell_size_m; }
  double CellCenterY(double row) const { return origin_y_m - (row + 0.5) * cell_size_m; }
  // Their inverses: the (fractional) column and row whose centre lies at world x or y, metres.
  double ColAt(double x_m) const { return (x_m - origin_x_m) / cell_size_m - 0.5; }
  double RowAt(double y_m) const { return (origin_y_m - y_m) / cell_size_m - 0.5; }
};

// The wire form of a grid's planes, kept by a decoder for backends that upload planes to a device
// (1 or 2 bytes per value instead of 4) and decode them there. Per channel: the dtype, the UINT8
// map, and the raw little-endian bytes — empty for a FLOAT32 channel, which the backend takes
// from the decoded plane. The bytes are owned (`bytes`) or, where `shared` is set, a view of
// memory that `keep_alive` keeps mapped (a client's shared-memory region, read in place instead
// of copied). Immutable once attached; shared by copies of the grid.
struct WirePlanes {
  std::array<PlaneDtype, kNumChannels> dtype{};
  std::array<float, kNumChannels> scale{};
  std::array<float, kNumChannels> offset{};
  std::array<std::string, kNumChannels> bytes;
  std::array<std::string_view, kNumChannels> shared{};
  std::vector<std::shared_ptr<const void>> keep_alive;

  // Channel c's bytes, wherever they are.
  std::string_view view(int c) const {
    return shared[c].data() != nullptr ? shared[c] : std::string_view(bytes[c]);
  }
};

class Grid {
 public:
  // An all-zero grid (every cell unknown: m(O) = m(F) = 0, no velocity). Fails with
  // INVALID_ARGUMENT when rows/cols are outside 1..kMaxGridDim, cell_size_m is not finite and
  // > 0, or an origin coordinate is not finite; the message names the field and the range.
  static absl::StatusOr<Grid> Create(const GridGeometry& geometry);
  // As Create, but the planes hold unspecified values: for decoders that write every cell of
  // every plane before the grid is read (it saves zeroing 28 bytes per cell, 10 MB at 600 x 600).
  static absl::StatusOr<Grid> CreateForOverwrite(const GridGeometry& geometry);

  const GridGeometry& geometry() const { return geometry_; }
  int rows() const { return geometry_.rows; }
  int cols() const { return geometry_.cols; }
  std::size_t cell_count() const { return geometry_.cell_count(); }

  // Mutable access to the planes decodes any plane still pending (DecodeOnFirstRead) and drops
  // wire_planes(): they could no longer match.
  std::span<float> plane(Channel c) {
    planes_.PrepareForWrite();
    return planes_.values[static_cast<int>(c)];
  }
  // Thread-safe; decodes the plane first when it is still pending (DecodeOnFirstRead).
  std::span<const float> plane(Channel c) const {
    planes_.Materialize(c);
    return planes_.values[static_cast<int>(c)];
  }
  float& at(Channel c, int row, int col) {
    return plane(c)[static_cast<std::size_t>(row) * geometry_.cols + col];
  }
  float at(Channel c, int row, int col) const {
    return plane(c)[static_cast<std::size_t>(row) * geometry_.cols + col];
  }
  // The value of one cell, without decoding a pending plane (DecodeOnFirstRead): the same float
  // that plane(c)[cell] reads. Thread-safe. For readers of a few cells of a plane (the
  // velocities of an object's cells). Precondition: cell < cell_count().
  float value(Channel c, std::size_t cell) const;

  // Frame identity; not interpreted by core.
  int64_t timestamp_us = 0;
  uint64_t frame_index = 0;
  std::string source_id;
  EgoPose ego;

  // The wire planes this grid was decoded from, or null. Non-null only while every plane holds
  // (or, pending, will hold) exactly what DecodePlane makes of them: the decoder attaches them,
  // and every mutable access to a plane (plane(), at()) drops them.
  const WirePlanes* wire_planes() const { return planes_.wire.get(); }
  // For decoders, after the planes are written. Precondition: `planes` decode to the planes.
  void set_wire_planes(std::shared_ptr<const WirePlanes> planes) {
    planes_.wire = std::move(planes);
  }
  // For decoders: channel c is decoded from wire_planes() when it is first read, not now (a
  // backend that uploads the wire bytes may leave most planes unread on the host). Precondition:
  // set_wire_planes() was called and DecodePlane accepts wire_planes()'s channel c for this
  // grid's size (checked by the decoder), so the later decode cannot fail.
  void DecodeOnFirstRead(Channel c);
  // Whether channel c is still waiting to be decoded (tests).
  bool is_pending(Channel c) const;

  // Moves the grid origin (keeps cell contents); used by producers that track the ego vehicle.
  void set_origin(double origin_x_m, double origin_y_m) {
    geometry_.origin_x_m = origin_x_m;
    geometry_.origin_y_m = origin_y_m;
  }

 private:
  // Value-initialises (zeroes) the planes when `zero`, else default-initialises them.
  Grid(const GridGeometry& geometry, bool zero);

  // An allocator whose default construction leaves a float uninitialised, so that resize()
  // without a value does not write the memory.
  template <typename T>
  struct DefaultInitAllocator : std::allocator<T> {
    template <typename U>
    struct rebind {
      using other = DefaultInitAllocator<U>;
    };
    using std::allocator<T>::allocator;
    template <typename U>
    void construct(U* p) noexcept {
      ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
      std::allocator_traits<std::allocator<T>>::construct(static_cast<std::allocator<T>&>(*this), p,
                                                          std::forward<Args>(args)...);
    }
  };

  // The plane values, the wire planes they came from and which are still to be decoded from
  // them. Copying decodes the source's pending planes first, so a copy never shares them.
  struct Pending;  // grid.cc: a mutex and a flag per channel
  struct Planes {
    Planes();
    ~Planes();
    Planes(const Planes& other);
    Planes& operator=(const Planes& other);
    Planes(Planes&& other) noexcept;
    Planes& operator=(Planes&& other) noexcept;

    void Materialize(Channel c) const {
      if (pending != nullptr) MaterializeSlow(c);
    }
    void MaterializeAll() const;
    void PrepareForWrite();  // MaterializeAll, then drop `wire`
    void MaterializeSlow(Channel c) const;

    // Written by const Materialize: a pending plane is filled once, under Pending's mutex.
    mutable std::array<std::vector<float, DefaultInitAllocator<float>>, kNumChannels> values;
    std::shared_ptr<const WirePlanes> wire;
    std::unique_ptr<Pending> pending;  // null when no plane is pending
  };

  GridGeometry geometry_;
  Planes planes_;
};

// Per-cell classes, numerically identical to dog.v1.CellClass.
enum class CellLabel : uint8_t {
  kFreeOrUnknown = 0,
  kStatic = 1,
  kDynamic = 2,
};

// A label plane as its bytes, for the functions that take label bytes (CellLabel is one byte,
// and unsigned char may view any object). The views alias `labels`.
static_assert(sizeof(CellLabel) == 1 && std::is_same_v<uint8_t, unsigned char>);
inline std::span<const uint8_t> LabelBytes(std::span<const CellLabel> labels) {
  return {reinterpret_cast<const uint8_t*>(labels.data()), labels.size()};
}
inline std::span<uint8_t> MutableLabelBytes(std::span<CellLabel> labels) {
  return {reinterpret_cast<uint8_t*>(labels.data()), labels.size()};
}

// Cells per class of a label plane whose every byte is a CellLabel value (0, 1 or 2; other
// values are not counted correctly). One vectorisable pass: a 600 x 600 plane in ~20 us, ten
// times faster than std::count twice.
struct LabelCounts {
  std::size_t is_static = 0;
  std::size_t dynamic = 0;
};
LabelCounts CountLabels(std::span<const uint8_t> labels);

// Default pignistic occupancy threshold: a cell is "occupied" when BetP(O) >= 0.7 (DESIGN §4).
inline constexpr float kDefaultOccupancyThreshold = 0.7f;

}  // namespace dog

#endif  // DOG_CORE_GRID_GRID_H_
