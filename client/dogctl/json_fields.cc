#include "client/dogctl/json_fields.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace dog::dogctl::json_fields {
namespace {

absl::Status Expected(std::string_view where, std::string_view key, std::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat(Path(where, key), ": expected ", std::string(what)));
}

}  // namespace

std::string Path(std::string_view where, std::string_view key) {
  if (where.empty()) return std::string(key);
  return absl::StrCat(std::string(where), ".", std::string(key));
}

std::string Path(std::string_view where, std::size_t index) {
  return absl::StrCat(std::string(where), "[", index, "]");
}

absl::StatusOr<Json> Parse(std::string_view text, std::string_view what) {
  if (text.size() > kMaxJsonBytes) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(what), ": ", text.size(),
                                                   " bytes exceed the limit of ", kMaxJsonBytes));
  }
  try {
    return Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(std::string(what), ": not valid JSON (", e.what(), ")"));
  }
}

const Json* Find(const Json& obj, std::string_view key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

absl::StatusOr<const Json*> Array(const Json& obj, std::string_view key, std::string_view where) {
  const Json* v = Find(obj, key);
  if (v == nullptr || !v->is_array()) return Expected(where, key, "an array");
  return v;
}

absl::StatusOr<const Json*> Object(const Json& obj, std::string_view key, std::string_view where) {
  const Json* v = Find(obj, key);
  if (v == nullptr || !v->is_object()) return Expected(where, key, "an object");
  return v;
}

absl::StatusOr<std::string> String(const Json& obj, std::string_view key, std::string_view where) {
  const Json* v = Find(obj, key);
  if (v == nullptr || !v->is_string()) return Expected(where, key, "a string");
  return v->get<std::string>();
}

absl::StatusOr<int64_t> Integer(const Json& obj, std::string_view key, std::string_view where) {
  const Json* v = Find(obj, key);
  if (v == nullptr || !v->is_number_integer()) return Expected(where, key, "an integer");
  return v->get<int64_t>();
}

absl::StatusOr<double> NumberOf(const Json& value, std::string_view where) {
  if (!value.is_number()) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(where), ": expected a number"));
  }
  const double d = value.get<double>();
  if (!std::isfinite(d)) {
    return absl::InvalidArgumentError(
        absl::StrCat(std::string(where), ": expected a finite number"));
  }
  return d;
}

absl::StatusOr<double> Number(const Json& obj, std::string_view key, std::string_view where) {
  const Json* v = Find(obj, key);
  if (v == nullptr) return Expected(where, key, "a number");
  return NumberOf(*v, Path(where, key));
}

absl::StatusOr<std::optional<double>> OptionalNumber(const Json& obj, std::string_view key,
                                                     std::string_view where) {
  const Json* v = Find(obj, key);
  if (v == nullptr || v->is_null()) return std::optional<double>();
  auto d = NumberOf(*v, Path(where, key));
  if (!d.ok()) return d.status();
  return std::optional<double>(*d);
}

absl::StatusOr<std::optional<std::string>> OptionalString(const Json& obj, std::string_view key,
                                                          std::string_view where) {
  const Json* v = Find(obj, key);
  if (v == nullptr || v->is_null()) return std::optional<std::string>();
  if (!v->is_string()) return Expected(where, key, "a string");
  return std::optional<std::string>(v->get<std::string>());
}

}  // namespace dog::dogctl::json_fields
