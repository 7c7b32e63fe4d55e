// Reader: walks a JSON document of a user's file, naming the field of every error
// ("SOURCE: field: what was expected"): what scenarios and the fleet table share.
#pragma once
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "core/error.hpp"

namespace airlane::core {

// walks a JSON document, naming the field of every error
class Reader {
 public:
  using json = nlohmann::json;
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(fmt::format("{}: {}: {}", source_, field, what));
  }

  void only_keys(const json& obj, const std::string& field, std::set<std::string> allowed) const {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (!allowed.count(it.key())) {
        std::string list;
        for (const auto& k : allowed) list += (list.empty() ? "" : ", ") + k;
        fail(join(field, it.key()), "unknown field (expected one of: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

  double number(const json& v, const std::string& field, double lo, double hi, bool lo_open = false) const {
    if (!v.is_number()) fail(field, fmt::format("expected a number, got {}", v.type_name()));
    double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi || (lo_open && x == lo)) {
      fail(field, fmt::format("expected a number in {}{}, {}], got {}", lo_open ? "(" : "[", lo, hi, x));
    }
    return x;
  }

  int integer(const json& v, const std::string& field, int lo, int hi) const {
    if (!v.is_number_integer()) fail(field, fmt::format("expected an integer, got {}", v.dump()));
    long long x = v.get<long long>();
    if (x < lo || x > hi) fail(field, fmt::format("expected an integer in [{}, {}], got {}", lo, hi, x));
    return int(x);
  }

  std::string string(const json& v, const std::string& field) const {
    if (!v.is_string()) fail(field, fmt::format("expected a string, got {}", v.type_name()));
    return v.get<std::string>();
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

}  // namespace airlane::core
