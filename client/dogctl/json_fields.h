// Checked access to untrusted JSON (nlohmann::json) for the annotation importers: every accessor
// names the field path in its error ("annotations[3].segmentation: expected an array") and never
// throws. Parse() bounds the input size and refuses invalid JSON with the parser's position.
#ifndef DOG_CLIENT_DOGCTL_JSON_FIELDS_H_
#define DOG_CLIENT_DOGCTL_JSON_FIELDS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "nlohmann/json.hpp"

namespace dog::dogctl::json_fields {

using Json = nlohmann::json;

// Largest accepted annotation file: 512 MiB.
inline constexpr std::size_t kMaxJsonBytes = 512u << 20;

// INVALID_ARGUMENT "<what>: not valid JSON (...)" or for an oversized input.
absl::StatusOr<Json> Parse(std::string_view text, std::string_view what);

// The member `key` of object `obj`; nullptr when absent (or `obj` is not an object).
const Json* Find(const Json& obj, std::string_view key);

// Required members of a given type; `where` is the path of `obj`.
absl::StatusOr<const Json*> Array(const Json& obj, std::string_view key, std::string_view where);
absl::StatusOr<const Json*> Object(const Json& obj, std::string_view key, std::string_view where);
absl::StatusOr<std::string> String(const Json& obj, std::string_view key, std::string_view where);
absl::StatusOr<int64_t> Integer(const Json& obj, std::string_view key, std::string_view where);
// A finite number (integer or float).
absl::StatusOr<double> Number(const Json& obj, std::string_view key, std::string_view where);

// A finite number held by `value` itself.
absl::StatusOr<double> NumberOf(const Json& value, std::string_view where);

// Optional members: nullopt when absent or null, an error when present with the wrong type.
absl::StatusOr<std::optional<double>> OptionalNumber(const Json& obj, std::string_view key,
                                                     std::string_view where);
absl::StatusOr<std::optional<std::string>> OptionalString(const Json& obj, std::string_view key,
                                                          std::string_view where);

// "where.key" / "where[i]".
std::string Path(std::string_view where, std::string_view key);
std::string Path(std::string_view where, std::size_t index);

}  // namespace dog::dogctl::json_fields

#endif  // DOG_CLIENT_DOGCTL_JSON_FIELDS_H_
