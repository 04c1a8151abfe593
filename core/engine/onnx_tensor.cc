#include "core/engine/onnx_tensor.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace dog::engine {

float HalfToFloat(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1fu;
  uint32_t mant = h & 0x3ffu;
  uint32_t bits;
  if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal: renormalise
      exp = 127 - 15 + 1;
      while ((mant & 0x400u) == 0) {
        mant <<= 1;
        --exp;
      }
      bits = sign | (exp << 23) | ((mant & 0x3ffu) << 13);
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | (mant << 13);
  } else {
    bits = sign | ((exp + 127 - 15) << 23) | (mant << 13);
  }
  float out;
  std::memcpy(&out, &bits, sizeof(out));
  return out;
}

absl::StatusOr<ConstTensor> DecodeTensor(const onnx::TensorProto& t, const std::string& what) {
  auto err = [&](const std::string& msg) {
    return absl::InvalidArgumentError(absl::StrCat(what, " '", t.name(), "': ", msg));
  };
  if (t.data_location() == onnx::TensorProto::EXTERNAL) {
    return err("external data is not supported; embed the weights in the model file");
  }
  ConstTensor out;
  int64_t count = 1;
  for (int64_t d : t.dims()) {
    if (d < 0 || d > kMaxInitializerElements ||
        count * std::max<int64_t>(d, 1) > kMaxInitializerElements) {
      return err("dimensions out of range");
    }
    out.dims.push_back(d);
    count *= d;
  }
  const std::string& raw = t.raw_data();
  const bool has_raw = t.has_raw_data();
  auto check_count = [&](int64_t n) -> absl::Status {
    if (n != count) {
      return err(absl::StrCat("holds ", n, " values; its dimensions say ", count));
    }
    return absl::OkStatus();
  };
  // Weights must be finite: a damaged file (one flipped exponent bit) or a broken export can
  // hold inf/nan, and the network would then answer nan for whole regions of every frame.
  auto check_finite = [&]() -> absl::Status {
    for (std::size_t k = 0; k < out.f.size(); ++k) {
      if (!std::isfinite(out.f[k])) {
        return err(absl::StrCat("value ", k, " is not finite (", out.f[k],
                                "); the file is damaged or was exported wrongly"));
      }
    }
    return absl::OkStatus();
  };
  switch (t.data_type()) {
    case onnx::TensorProto::FLOAT: {
      out.is_float = true;
      if (has_raw) {
        if (raw.size() % 4 != 0) return err("raw_data size is not a multiple of 4");
        if (auto s = check_count(static_cast<int64_t>(raw.size() / 4)); !s.ok()) return s;
        out.f.resize(count);
        if (count > 0) std::memcpy(out.f.data(), raw.data(), raw.size());
      } else {
        if (auto s = check_count(t.float_data_size()); !s.ok()) return s;
        out.f.assign(t.float_data().begin(), t.float_data().end());
      }
      if (auto s = check_finite(); !s.ok()) return s;
      return out;
    }
    case onnx::TensorProto::FLOAT16: {
      out.is_float = true;
      out.f.resize(count);
      if (has_raw) {
        if (raw.size() % 2 != 0) return err("raw_data size is not a multiple of 2");
        if (auto s = check_count(static_cast<int64_t>(raw.size() / 2)); !s.ok()) return s;
        for (int64_t k = 0; k < count; ++k) {
          uint16_t h;
          std::memcpy(&h, raw.data() + 2 * k, 2);
          out.f[k] = HalfToFloat(h);
        }
      } else {
        if (auto s = check_count(t.int32_data_size()); !s.ok()) return s;
        for (int64_t k = 0; k < count; ++k) {
          out.f[k] = HalfToFloat(static_cast<uint16_t>(t.int32_data(static_cast<int>(k))));
        }
      }
      if (auto s = check_finite(); !s.ok()) return s;
      return out;
    }
    case onnx::TensorProto::INT64:
    case onnx::TensorProto::INT32: {
      const int width = t.data_type() == onnx::TensorProto::INT64 ? 8 : 4;
      if (has_raw) {
        if (raw.size() % width != 0) return err("raw_data size does not match its type");
        if (auto s = check_count(static_cast<int64_t>(raw.size() / width)); !s.ok()) return s;
        out.i.resize(count);
        for (int64_t k = 0; k < count; ++k) {
          if (width == 8) {
            std::memcpy(&out.i[k], raw.data() + 8 * k, 8);
          } else {
            int32_t v;
            std::memcpy(&v, raw.data() + 4 * k, 4);
            out.i[k] = v;
          }
        }
      } else if (width == 8) {
        if (auto s = check_count(t.int64_data_size()); !s.ok()) return s;
        out.i.assign(t.int64_data().begin(), t.int64_data().end());
      } else {
        if (auto s = check_count(t.int32_data_size()); !s.ok()) return s;
        out.i.assign(t.int32_data().begin(), t.int32_data().end());
      }
      return out;
    }
    default:
      return err(absl::StrCat("data type ", t.data_type(),
                              " is not supported (float32, float16, int64, int32)"));
  }
}

}  // namespace dog::engine
