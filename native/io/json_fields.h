// Checked reading of JSON fields: the type, the range and the integer width of every value is
// checked before it is used, and the first failure becomes "file: field: problem", naming the
// allowed range (native/README.md, "Inputs").
#pragma once

#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "util/status.h"

namespace lumitree {

// An interval of allowed numbers; an open end excludes its bound.
struct NumberRange {
  double lo = -1e300;
  double hi = 1e300;
  bool lo_open = false;
  bool hi_open = false;

  bool Contains(double v) const;
  std::string ToString() const;  // "(0, 1]"
};

class JsonFields {
 public:
  using json = nlohmann::json;
  explicit JsonFields(std::string file) : file_(std::move(file)) {}

  bool failed() const { return !error_.empty(); }
  // "file: field: problem" for the first failure.
  Status status() const { return Status::Error(file_ + ": " + error_); }
  void Fail(const std::string& field, const std::string& problem);

  // Each accessor returns the value of obj[key] (`field` is its path for messages), or the
  // fallback when the key is absent and a fallback is given. A missing required key, a wrong
  // type or a value outside the range records a failure and returns a harmless value.
  double Number(const json& obj, std::string_view key, const std::string& field,
                const NumberRange& range, std::optional<double> fallback = std::nullopt);
  // The same for a value already in hand (a list element).
  double NumberValue(const json& v, const std::string& field, const NumberRange& range);
  int64_t Integer(const json& obj, std::string_view key, const std::string& field, int64_t lo,
                  int64_t hi, std::optional<int64_t> fallback = std::nullopt);
  std::string String(const json& obj, std::string_view key, const std::string& field,
                     std::initializer_list<std::string_view> allowed,
                     std::optional<std::string> fallback = std::nullopt);
  // obj[key] if it is an object (or array); nullptr, with a failure if `required`, otherwise.
  const json* Object(const json& obj, std::string_view key, const std::string& field,
                     bool required);
  const json* Array(const json& obj, std::string_view key, const std::string& field, bool required);

 private:
  const json* Container(const json& obj, std::string_view key, const std::string& field,
                        bool required, json::value_t type);
  const json* Find(const json& obj, std::string_view key, const std::string& field, bool required);

  std::string file_;
  std::string error_;
};

}  // namespace lumitree
