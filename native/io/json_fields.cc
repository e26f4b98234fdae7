#include "io/json_fields.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace lumitree {
namespace {

std::string Shortest(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// The value as written, shortened so that a hostile file cannot make the message huge.
std::string Shown(const nlohmann::json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

}  // namespace

bool NumberRange::Contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  return hi_open ? v < hi : v <= hi;
}

std::string NumberRange::ToString() const {
  return std::string(lo_open ? "(" : "[") + Shortest(lo) + ", " + Shortest(hi) +
         (hi_open ? ")" : "]");
}

void JsonFields::Fail(const std::string& field, const std::string& problem) {
  if (error_.empty()) error_ = field + ": " + problem;
}

const nlohmann::json* JsonFields::Find(const json& obj, std::string_view key,
                                       const std::string& field, bool required) {
  if (!obj.is_object()) {
    Fail(field, "its parent is not an object");
    return nullptr;
  }
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) Fail(field, "missing");
    return nullptr;
  }
  return &*it;
}

double JsonFields::Number(const json& obj, std::string_view key, const std::string& field,
                          const NumberRange& range, std::optional<double> fallback) {
  const json* v = Find(obj, key, field, !fallback);
  if (!v) return fallback.value_or(0.0);
  const double d = NumberValue(*v, field, range);
  return failed() ? fallback.value_or(0.0) : d;
}

double JsonFields::NumberValue(const json& v, const std::string& field, const NumberRange& range) {
  if (!v.is_number() || !range.Contains(v.get<double>())) {
    Fail(field, "expected a number in " + range.ToString() + " (got " + Shown(v) + ")");
    return 0.0;
  }
  return v.get<double>();
}

int64_t JsonFields::Integer(const json& obj, std::string_view key, const std::string& field,
                            int64_t lo, int64_t hi, std::optional<int64_t> fallback) {
  const json* v = Find(obj, key, field, !fallback);
  if (!v) return fallback.value_or(lo);
  const std::string expected =
      "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  // An unsigned value above int64's range would wrap if read as signed, so it is out of range.
  const bool fits = v->is_number_integer() &&
                    !(v->is_number_unsigned() &&
                      v->get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max()));
  if (!fits || v->get<int64_t>() < lo || v->get<int64_t>() > hi) {
    Fail(field, expected + " (got " + Shown(*v) + ")");
    return fallback.value_or(lo);
  }
  return v->get<int64_t>();
}

std::string JsonFields::String(const json& obj, std::string_view key, const std::string& field,
                               std::initializer_list<std::string_view> allowed,
                               std::optional<std::string> fallback) {
  const json* v = Find(obj, key, field, !fallback);
  if (!v) return fallback.value_or("");
  std::string expected = "expected a string";
  if (allowed.size() > 0) {
    expected += ", one of";
    for (std::string_view a : allowed) expected += " \"" + std::string(a) + "\"";
  }
  if (!v->is_string()) {
    Fail(field, expected + " (got " + Shown(*v) + ")");
    return fallback.value_or("");
  }
  const std::string s = v->get<std::string>();
  bool ok = allowed.size() == 0;
  for (std::string_view a : allowed) ok = ok || s == a;
  if (!ok) {
    Fail(field, expected + " (got " + Shown(*v) + ")");
    return fallback.value_or("");
  }
  return s;
}

const nlohmann::json* JsonFields::Container(const json& obj, std::string_view key,
                                            const std::string& field, bool required,
                                            json::value_t type) {
  const json* v = Find(obj, key, field, required);
  if (v && v->type() != type) {
    Fail(field, type == json::value_t::object ? "expected an object" : "expected a list");
    return nullptr;
  }
  return v;
}

const nlohmann::json* JsonFields::Object(const json& obj, std::string_view key,
                                         const std::string& field, bool required) {
  return Container(obj, key, field, required, json::value_t::object);
}

const nlohmann::json* JsonFields::Array(const json& obj, std::string_view key,
                                        const std::string& field, bool required) {
  return Container(obj, key, field, required, json::value_t::array);
}

}  // namespace lumitree
