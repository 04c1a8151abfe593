// The cpu backend's host kernels against double-precision definitions: the exp they use, the
// two-class softmax (extreme logits, ties, NaN, lengths that are no multiple of a chunk or vector)
// and the narrow deconvolution (the ONNX ConvTranspose definition as a gather).
#include "core/engine/cpu/host_kernels.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace dog::engine::cpu {
namespace {

TEST(HostKernelsTest, ExpMatchesTheLibraryAcrossItsRange) {
  double worst = 0;
  for (int i = 0; i <= 2'000'000; ++i) {
    const float x = -103.0f * static_cast<float>(i) / 2'000'000.0f;
    const double exact = std::exp(static_cast<double>(x));
    const double got = ExpNonPositive(x);
    if (exact >= FLT_MIN) {
      worst = std::max(worst, std::fabs(got - exact) / exact);
    } else {
      // Subnormal results: within one subnormal step (plus the relative error).
      ASSERT_LE(std::fabs(got - exact), 3e-7 * exact + std::numeric_limits<float>::denorm_min())
          << "x = " << x;
    }
  }
  EXPECT_LT(worst, 3e-7);
  EXPECT_EQ(ExpNonPositive(0.0f), 1.0f);
  EXPECT_EQ(ExpNonPositive(5.0f), 1.0f);  // clamped to 0
  EXPECT_LE(ExpNonPositive(-1000.0f), 2 * std::numeric_limits<float>::denorm_min());
  EXPECT_LE(ExpNonPositive(std::numeric_limits<float>::quiet_NaN()),
            2 * std::numeric_limits<float>::denorm_min());
}

TEST(HostKernelsTest, TwoClassSoftmaxMatchesTheDefinition) {
  const std::ptrdiff_t batch = 3, cells = 2 * 16384 + 37;
  std::mt19937 rng(7);
  std::normal_distribution<float> logit(0.0f, 8.0f);
  std::vector<float> x(batch * 2 * cells), y(x.size(), -1.0f);
  for (float& v : x) v = logit(rng);
  // Extremes and ties at the start, in the middle of a chunk and at the very end.
  const float special[][2] = {{0, 0}, {200, -200}, {-200, 200}, {88, 0}, {0, 104}, {3, 3}};
  for (std::ptrdiff_t at : {std::ptrdiff_t{0}, std::ptrdiff_t{16380}, cells - 6}) {
    for (int k = 0; k < 6; ++k) {
      x[at + k] = special[k][0];
      x[cells + at + k] = special[k][1];
    }
  }
  const std::ptrdiff_t nan_cell = 2 * cells + 100;  // sample 1, cell 100
  x[nan_cell] = std::numeric_limits<float>::quiet_NaN();
  TwoClassSoftmax(x.data(), y.data(), batch, cells);
  for (std::ptrdiff_t n = 0; n < batch; ++n) {
    for (std::ptrdiff_t i = 0; i < cells; ++i) {
      const std::ptrdiff_t a = n * 2 * cells + i, b = a + cells;
      if (a == nan_cell) {
        EXPECT_TRUE(std::isnan(y[a]) && std::isnan(y[b]));
        continue;
      }
      const double d = static_cast<double>(x[a]) - x[b];
      const double p0 = 1.0 / (1.0 + std::exp(-d)), p1 = 1.0 / (1.0 + std::exp(d));
      // The float difference x0 - x1 is rounded (half an ulp of d): the smaller probability,
      // about exp(-|d|), inherits that as a relative error of up to |d| * 2^-24.
      const double relative = 1e-6 + std::fabs(d) * 6e-8;
      for (auto [got, exact] : {std::pair<double, double>{y[a], p0}, {y[b], p1}}) {
        const double tolerance = exact >= FLT_MIN ? relative * exact : 2e-45;
        ASSERT_NEAR(got, exact, tolerance) << "sample " << n << " cell " << i << " d " << d;
      }
    }
  }
}

// y[n][co][oy][ox] = bias[co] + sum over ci, ky, kx with oy = iy*sh - pt + ky, ox = ix*sw - pl + kx
// of x[n][ci][iy][ix] * w[ci][co][ky][kx].
std::vector<double> ReferenceDeconv(const NarrowDeconvShape& s, const std::vector<float>& w,
                                    const std::vector<float>& bias, const std::vector<float>& x) {
  std::vector<double> y(s.batch * s.cout * s.oh * s.ow);
  for (std::ptrdiff_t n = 0; n < s.batch; ++n) {
    for (std::ptrdiff_t co = 0; co < s.cout; ++co) {
      for (std::ptrdiff_t oy = 0; oy < s.oh; ++oy) {
        for (std::ptrdiff_t ox = 0; ox < s.ow; ++ox) {
          double sum = bias[co];
          for (std::ptrdiff_t ci = 0; ci < s.cin; ++ci) {
            for (int ky = 0; ky < s.kh; ++ky) {
              const std::ptrdiff_t ty = oy + s.pt - ky;
              if (ty < 0 || ty % s.sh != 0 || ty / s.sh >= s.ih) continue;
              for (int kx = 0; kx < s.kw; ++kx) {
                const std::ptrdiff_t tx = ox + s.pl - kx;
                if (tx < 0 || tx % s.sw != 0 || tx / s.sw >= s.iw) continue;
                sum += static_cast<double>(
                           x[((n * s.cin + ci) * s.ih + ty / s.sh) * s.iw + tx / s.sw]) *
                       w[((ci * s.cout + co) * s.kh + ky) * s.kw + kx];
              }
            }
          }
          y[((n * s.cout + co) * s.oh + oy) * s.ow + ox] = sum;
        }
      }
    }
  }
  return y;
}

TEST(HostKernelsTest, NarrowDeconvolutionMatchesTheOnnxDefinition) {
  // batch, cin, ih, iw, cout, oh, ow, kh, kw, sh, sw, pt, pl
  const NarrowDeconvShape shapes[] = {
      {2, 2, 5, 4, 2, 5 * 8, 4 * 8, 16, 16, 8, 8, 4, 4},        // x8, FCN-style crop padding
      {1, 3, 6, 7, 3, 2 * 6 + 1, 2 * 7 + 1, 4, 3, 2, 2, 1, 0},  // odd sizes, output padding
      {3, 1, 3, 3, 2, 9, 9, 3, 3, 3, 3, 0, 0},                  // stride = kernel: no overlap
      {1, 2, 5, 5, 2, 6, 6, 4, 4, 2, 2, 0, 0},  // cropped output: the last inputs reach no cell
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const NarrowDeconvShape& s : shapes) {
    for (Activation act : {Activation::kNone, Activation::kRelu, Activation::kSigmoid}) {
      std::vector<float> w(s.cin * s.cout * s.kh * s.kw), bias(s.cout),
          x(s.batch * s.cin * s.ih * s.iw);
      for (float& v : w) v = u(rng);
      for (float& v : bias) v = u(rng);
      for (float& v : x) v = u(rng);
      std::vector<float> y(s.batch * s.cout * s.oh * s.ow, std::nanf(""));
      NarrowDeconvolution(s, w, bias, act, x.data(), y.data());
      const std::vector<double> ref = ReferenceDeconv(s, w, bias, x);
      for (std::size_t i = 0; i < y.size(); ++i) {
        double e = ref[i];
        if (act == Activation::kRelu) e = std::max(e, 0.0);
        if (act == Activation::kSigmoid) e = 1.0 / (1.0 + std::exp(-e));
        ASSERT_NEAR(y[i], e, 1e-5 * (1 + std::fabs(e))) << "element " << i << " of cin " << s.cin;
      }
    }
  }
}

}  // namespace
}  // namespace dog::engine::cpu
