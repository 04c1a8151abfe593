#include "sim/filter/particle_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "sim/common/normal_table.h"
#include "sim/common/rng.h"
#include "sim/filter/particle_ops.h"

namespace dog::sim {
namespace {

// RNG stream purposes.
constexpr uint64_t kPurposeInit = 1, kPurposePredict = 2, kPurposeBirth = 3, kPurposeResample = 4;

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

absl::Status CheckDogFilterParams(const DogFilterParams& p) {
  auto bad = [](const char* name, double v, const char* expected) {
    return absl::InvalidArgumentError(
        absl::StrCat("dog filter parameter ", name, " = ", v, "; expected ", expected));
  };
  if (p.persistent_particles < 1)
    return bad("persistent_particles", p.persistent_particles, ">= 1");
  if (p.persistent_particles > 200'000'000) {
    return bad("persistent_particles", p.persistent_particles, "<= 2e8");
  }
  if (p.newborn_particles < 0 || p.newborn_particles > 100'000'000) {
    return bad("newborn_particles", p.newborn_particles, "in [0, 1e8]");
  }
  if (!(p.persistence_prob > 0.0f && p.persistence_prob <= 1.0f)) {
    return bad("persistence_prob", p.persistence_prob, "in (0, 1]");
  }
  if (!(p.birth_prob > 0.0f && p.birth_prob <= 1.0f)) {
    return bad("birth_prob", p.birth_prob, "in (0, 1]");
  }
  if (!(p.process_noise_position_m >= 0.0f) || !std::isfinite(p.process_noise_position_m)) {
    return bad("process_noise_position_m", p.process_noise_position_m, "finite and >= 0");
  }
  if (!(p.process_noise_velocity_mps >= 0.0f) || !std::isfinite(p.process_noise_velocity_mps)) {
    return bad("process_noise_velocity_mps", p.process_noise_velocity_mps, "finite and >= 0");
  }
  if (!(p.birth_velocity_std_mps >= 0.0f) || !std::isfinite(p.birth_velocity_std_mps)) {
    return bad("birth_velocity_std_mps", p.birth_velocity_std_mps, "finite and >= 0");
  }
  if (!(p.freespace_discount >= 0.0f && p.freespace_discount <= 1.0f)) {
    return bad("freespace_discount", p.freespace_discount, "in [0, 1]");
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<ParticleDogFilter>> ParticleDogFilter::Create(
    const DogFilterParams& params, const GridGeometry& geometry, ThreadPool* pool) {
  if (absl::Status s = CheckDogFilterParams(params); !s.ok()) return s;
  if (geometry.rows < 1 || geometry.cols < 1 || geometry.rows > kMaxGridDim ||
      geometry.cols > kMaxGridDim || !(geometry.cell_size_m > 0.0f)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "dog filter geometry ", geometry.rows, "x", geometry.cols, " cells of ",
        geometry.cell_size_m, " m; expected 1..", kMaxGridDim, " rows/cols and cell size > 0"));
  }
  if (pool == nullptr) return absl::InvalidArgumentError("dog filter: thread pool is null");
  return std::make_unique<ParticleDogFilter>(Key{}, params, geometry, pool);
}

ParticleDogFilter::ParticleDogFilter(Key, const DogFilterParams& params,
                                     const GridGeometry& geometry, ThreadPool* pool)
    : params_(params), geometry_(geometry), pool_(pool) {
  const size_t n = static_cast<size_t>(params.persistent_particles);
  const size_t cells = geometry.cell_count();
  particles_.Resize(n, /*with_cell=*/true);
  free_prev_.assign(cells, 0.0f);
  rho_b_.assign(cells, 0.0f);
  mu_.assign(cells, 0.0f);
  // Initial particles: uniform over the grid, birth velocity spread, zero weight (the first
  // measurement creates all mass through birth).
  const CounterRng rng(StreamKey(params.seed, kPurposeInit, 0));
  const NormalTable& normal = NormalTable::Get();
  const float width = geometry.cols * geometry.cell_size_m;
  const float height = geometry.rows * geometry.cell_size_m;
  pool_->ParallelFor(static_cast<int64_t>(n), kReductionChunks, [&](int, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      const uint64_t bits = rng.Bits(static_cast<uint64_t>(i));
      particles_.x[i] = width * CounterRng::ToUnitFloat(static_cast<uint32_t>(bits));
      particles_.y[i] = height * CounterRng::ToUnitFloat(static_cast<uint32_t>(bits >> 32));
      const uint64_t bits2 = rng.Bits(static_cast<uint64_t>(i) + n);
      particles_.vx[i] = params_.birth_velocity_std_mps * normal.Sample(bits2 & 0xFFFF);
      particles_.vy[i] = params_.birth_velocity_std_mps * normal.Sample((bits2 >> 16) & 0xFFFF);
      particles_.w[i] = 0.0f;
    }
  });
}

size_t ParticleDogFilter::memory_bytes() const {
  return particles_.bytes() + sorted_.bytes() + newborn_.bytes() +
         (cell_start_.capacity() + sort_scratch_.capacity()) * sizeof(int32_t) +
         (free_prev_.capacity() + rho_b_.capacity() + mu_.capacity()) * sizeof(float);
}

void ParticleDogFilter::ShiftFreeMass(int shift_cols, int shift_rows) {
  if (shift_cols == 0 && shift_rows == 0) return;
  // New cell (r, c) was old cell (r + shift_rows, c + shift_cols).
  const int rows = geometry_.rows, cols = geometry_.cols;
  std::vector<float> shifted(free_prev_.size(), 0.0f);
  for (int r = 0; r < rows; ++r) {
    const int ro = r + shift_rows;
    if (ro < 0 || ro >= rows) continue;
    for (int c = 0; c < cols; ++c) {
      const int co = c + shift_cols;
      if (co < 0 || co >= cols) continue;
      shifted[static_cast<size_t>(r) * cols + c] = free_prev_[static_cast<size_t>(ro) * cols + co];
    }
  }
  free_prev_.swap(shifted);
}

void ParticleDogFilter::Predict(double dt, int shift_cols, int shift_rows) {
  const float T = static_cast<float>(dt);
  const float noise_scale = std::sqrt(static_cast<float>(dt) / 0.1f);
  const float sp = params_.process_noise_position_m * noise_scale;
  const float sv = params_.process_noise_velocity_mps * noise_scale;
  const float ps = params_.persistence_prob;
  const float cs = geometry_.cell_size_m;
  const float inv_cs = 1.0f / cs;
  const float dx = shift_cols * cs, dy = shift_rows * cs;
  const int rows = geometry_.rows, cols = geometry_.cols;
  const int32_t off_grid = static_cast<int32_t>(geometry_.cell_count());
  const CounterRng rng(StreamKey(params_.seed, kPurposePredict, steps_));
  const NormalTable& normal = NormalTable::Get();
  ParticleArrays& p = particles_;
  pool_->ParallelFor(static_cast<int64_t>(p.size()), kReductionChunks,
                     [&](int, int64_t b, int64_t e) {
                       for (int64_t i = b; i < e; ++i) {
                         float n[4];
                         normal.Sample4(rng.Bits(static_cast<uint64_t>(i)), n);
                         const float vx = p.vx[i], vy = p.vy[i];
                         // Grid-local y grows with -world y.
                         const float x = p.x[i] + vx * T + sp * n[0] - dx;
                         const float y = p.y[i] - vy * T + sp * n[1] - dy;
                         p.x[i] = x;
                         p.y[i] = y;
                         p.vx[i] = vx + sv * n[2];
                         p.vy[i] = vy + sv * n[3];
                         const int c = static_cast<int>(std::floor(x * inv_cs));
                         const int r = static_cast<int>(std::floor(y * inv_cs));
                         if (c >= 0 && c < cols && r >= 0 && r < rows) {
                           p.cell[i] = r * cols + c;
                           p.w[i] *= ps;
                         } else {
                           p.cell[i] = off_grid;
                           p.w[i] = 0.0f;
                         }
                       }
                     });
}

void ParticleDogFilter::UpdateAndMoments(const MeasurementGrid& z, double dt, Grid* out,
                                         double* update_ms, double* moments_ms) {
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t cells = static_cast<int64_t>(geometry_.cell_count());
  const float alpha = std::pow(params_.freespace_discount, static_cast<float>(dt / 0.1));
  const float pb = params_.birth_prob;
  float* occ_out = out->plane(Channel::kOccMass).data();
  float* free_out = out->plane(Channel::kFreeMass).data();
  const int32_t* start = cell_start_.data();
  ParticleArrays& s = sorted_;
  pool_->ParallelFor(cells, kReductionChunks, [&](int, int64_t b, int64_t e) {
    for (int64_t c = b; c < e; ++c) {
      const int32_t i0 = start[c], i1 = start[c + 1];
      float sum_w = 0.0f;
      for (int32_t i = i0; i < i1; ++i) sum_w += s.w[i];
      const float mo_p = std::min(sum_w, 1.0f);
      const float mf_p = std::min(alpha * free_prev_[c], 1.0f - mo_p);
      const float zo = z.occ[c], zf = z.free[c];
      const float theta_p = std::max(0.0f, 1.0f - mo_p - mf_p);
      const float conflict = mo_p * zf + mf_p * zo;
      const float norm = 1.0f / std::max(1.0f - conflict, 1e-6f);
      float mo = (mo_p * (1.0f - zf) + theta_p * zo) * norm;
      float mf = (mf_p * (1.0f - zo) + theta_p * zf) * norm;
      mo = std::clamp(mo, 0.0f, 1.0f);
      mf = std::clamp(mf, 0.0f, 1.0f - mo);
      const float rho_b = mo * pb * (1.0f - mo_p) / (mo_p + pb * (1.0f - mo_p));
      const float rho_p = std::max(0.0f, mo - rho_b);
      const float mu = sum_w > 0.0f ? rho_p / sum_w : 0.0f;
      for (int32_t i = i0; i < i1; ++i) s.w[i] *= mu;
      rho_b_[c] = rho_b;
      mu_[c] = mu;
      free_prev_[c] = mf;
      occ_out[c] = mo;
      free_out[c] = mf;
    }
  });
  *update_ms = MsSince(t0);
  const auto t1 = std::chrono::steady_clock::now();
  float* vx_out = out->plane(Channel::kVelX).data();
  float* vy_out = out->plane(Channel::kVelY).data();
  float* varx_out = out->plane(Channel::kVarVx).data();
  float* vary_out = out->plane(Channel::kVarVy).data();
  float* cov_out = out->plane(Channel::kCovVxy).data();
  pool_->ParallelFor(cells, kReductionChunks, [&](int, int64_t b, int64_t e) {
    for (int64_t c = b; c < e; ++c) {
      const int32_t i0 = start[c], i1 = start[c + 1];
      double sw = 0.0, sx = 0.0, sy = 0.0;
      for (int32_t i = i0; i < i1; ++i) {
        sw += s.w[i];
        sx += static_cast<double>(s.w[i]) * s.vx[i];
        sy += static_cast<double>(s.w[i]) * s.vy[i];
      }
      if (sw < kMinMomentMass) {
        vx_out[c] = vy_out[c] = varx_out[c] = vary_out[c] = cov_out[c] = 0.0f;
        continue;
      }
      const double mx = sx / sw, my = sy / sw;
      double cxx = 0.0, cyy = 0.0, cxy = 0.0;
      for (int32_t i = i0; i < i1; ++i) {
        const double ex = s.vx[i] - mx, ey = s.vy[i] - my;
        cxx += s.w[i] * ex * ex;
        cyy += s.w[i] * ey * ey;
        cxy += s.w[i] * ex * ey;
      }
      cxx = std::max(0.0, cxx / sw);
      cyy = std::max(0.0, cyy / sw);
      const double lim = std::sqrt(cxx * cyy);
      cxy = std::clamp(cxy / sw, -lim, lim);
      vx_out[c] = static_cast<float>(mx);
      vy_out[c] = static_cast<float>(my);
      varx_out[c] = static_cast<float>(cxx);
      vary_out[c] = static_cast<float>(cyy);
      cov_out[c] = static_cast<float>(cxy);
    }
  });
  *moments_ms = MsSince(t1);
}

void ParticleDogFilter::Birth() {
  const int64_t cells = static_cast<int64_t>(geometry_.cell_count());
  const int64_t nb = params_.newborn_particles;
  // Per-chunk sums, then a deterministic prefix over cells (double).
  std::vector<double> chunk_sum(kReductionChunks, 0.0);
  pool_->ParallelFor(cells, kReductionChunks, [&](int t, int64_t b, int64_t e) {
    double acc = 0.0;
    for (int64_t c = b; c < e; ++c) acc += rho_b_[c];
    chunk_sum[t] = acc;
  });
  std::vector<double> chunk_begin(kReductionChunks + 1, 0.0);
  for (int t = 0; t < kReductionChunks; ++t) chunk_begin[t + 1] = chunk_begin[t] + chunk_sum[t];
  const double total = chunk_begin[kReductionChunks];
  if (!(total > 0.0) || nb == 0) {
    newborn_.Resize(0, false);
    return;
  }
  newborn_.Resize(static_cast<size_t>(nb), false);
  const CounterRng rng(StreamKey(params_.seed, kPurposeBirth, steps_));
  const NormalTable& normal = NormalTable::Get();
  const float cs = geometry_.cell_size_m;
  const float sb = params_.birth_velocity_std_mps;
  const int cols = geometry_.cols;
  const double scale = static_cast<double>(nb) / total;
  auto index_at = [&](double cum) { return std::clamp<int64_t>(std::llround(cum * scale), 0, nb); };
  pool_->ParallelFor(cells, kReductionChunks, [&](int t, int64_t b, int64_t e) {
    // Chunk t owns newborn indices [first, last); its last cell absorbs rounding.
    const int64_t first = index_at(chunk_begin[t]);
    const int64_t last = t + 1 == kReductionChunks ? nb : index_at(chunk_begin[t + 1]);
    double cum = chunk_begin[t];
    int64_t k = first;
    for (int64_t c = b; c < e; ++c) {
      cum += rho_b_[c];
      const int64_t k_end = c + 1 == e ? last : std::clamp(index_at(cum), k, last);
      const int64_t count = k_end - k;
      if (count <= 0) continue;
      const float w = static_cast<float>(rho_b_[c] / count);
      const float x0 = static_cast<float>(c % cols) * cs;
      const float y0 = static_cast<float>(c / cols) * cs;
      for (int64_t j = k; j < k_end; ++j) {
        const uint64_t bits = rng.Bits(static_cast<uint64_t>(j));
        newborn_.x[j] = x0 + cs * (static_cast<float>(bits & 0xFFFF) + 0.5f) / 65536.0f;
        newborn_.y[j] = y0 + cs * (static_cast<float>((bits >> 16) & 0xFFFF) + 0.5f) / 65536.0f;
        newborn_.vx[j] = sb * normal.Sample(static_cast<uint32_t>(bits >> 32));
        newborn_.vy[j] = sb * normal.Sample(static_cast<uint32_t>(bits >> 48));
        newborn_.w[j] = w;
      }
      k = k_end;
    }
  });
}

absl::Status ParticleDogFilter::Step(const MeasurementGrid& z, double dt, Grid* out,
                                     DogStageTimes* times) {
  const GridGeometry& g = z.geometry;
  if (g.rows != geometry_.rows || g.cols != geometry_.cols ||
      g.cell_size_m != geometry_.cell_size_m || z.occ.size() != geometry_.cell_count() ||
      z.free.size() != geometry_.cell_count()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "measurement grid ", g.rows, "x", g.cols, " at ", g.cell_size_m, " m; expected ",
        geometry_.rows, "x", geometry_.cols, " at ", geometry_.cell_size_m, " m"));
  }
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    return absl::InvalidArgumentError(absl::StrCat("dt = ", dt, " s; expected finite and > 0"));
  }
  const double cs = geometry_.cell_size_m;
  const double fc = (g.origin_x_m - geometry_.origin_x_m) / cs;
  const double fr = (geometry_.origin_y_m - g.origin_y_m) / cs;
  const int shift_cols = static_cast<int>(std::lround(fc));
  const int shift_rows = static_cast<int>(std::lround(fr));
  if (std::abs(fc - shift_cols) > 1e-3 || std::abs(fr - shift_rows) > 1e-3) {
    return absl::InvalidArgumentError(
        absl::StrCat("grid origin moved by (", fc, ", ", fr, ") cells; expected whole cells"));
  }
  if (out->rows() != g.rows || out->cols() != g.cols ||
      out->geometry().cell_size_m != g.cell_size_m) {
    absl::StatusOr<Grid> fresh = Grid::Create(g);
    if (!fresh.ok()) return fresh.status();
    *out = *std::move(fresh);
  }
  out->set_origin(g.origin_x_m, g.origin_y_m);
  DogStageTimes local;
  DogStageTimes& tm = times != nullptr ? *times : local;

  auto t = std::chrono::steady_clock::now();
  ShiftFreeMass(shift_cols, shift_rows);
  Predict(dt, shift_cols, shift_rows);
  geometry_.origin_x_m = g.origin_x_m;
  geometry_.origin_y_m = g.origin_y_m;
  tm.predict_ms = MsSince(t);

  t = std::chrono::steady_clock::now();
  CountingSortByCell(particles_, static_cast<int32_t>(geometry_.cell_count()), sorted_, cell_start_,
                     sort_scratch_, *pool_);
  alive_ = cell_start_[geometry_.cell_count()];
  tm.assign_ms = MsSince(t);

  UpdateAndMoments(z, dt, out, &tm.update_ms, &tm.moments_ms);

  t = std::chrono::steady_clock::now();
  Birth();
  tm.birth_ms = MsSince(t);

  t = std::chrono::steady_clock::now();
  const CounterRng rng(StreamKey(params_.seed, kPurposeResample, steps_));
  const double offset = CounterRng::ToUnitFloat(static_cast<uint32_t>(rng.Bits(0)));
  SystematicResample(sorted_, alive_, newborn_, static_cast<int64_t>(newborn_.size()),
                     params_.persistent_particles, offset, particles_, *pool_);
  tm.resample_ms = MsSince(t);
  ++steps_;
  return absl::OkStatus();
}

}  // namespace dog::sim
