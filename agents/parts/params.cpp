#include "agents/parts/params.h"

#include <spdlog/fmt/fmt.h>

#include <cmath>
#include <stdexcept>

#include "common/config.h"

namespace pitwall {

PartSpec with_params(PartSpec part, const std::vector<ParamSpec>& more) {
  part.params.insert(part.params.end(), more.begin(), more.end());
  return part;
}

std::string num(double v) { return fmt::format("{}", v); }

Params::Params(const google::protobuf::Map<std::string, std::string>& values, std::string owner,
               const std::vector<const PartSpec*>& parts)
    : values_(values.begin(), values.end()), owner_(std::move(owner)) {
  for (const PartSpec* part : parts)
    for (const ParamSpec& p : part->params)
      if (!declared_.emplace(p.name, &p).second)
        throw std::logic_error(owner_ + ": parameter '" + p.name + "' declared by two parts");
  std::string unknown;
  for (const auto& [k, v] : values_)
    if (!declared_.count(k)) unknown += (unknown.empty() ? "" : ", ") + k;
  if (!unknown.empty()) throw ConfigError(owner_ + ": unknown parameter(s): " + unknown);
}

const ParamSpec& Params::spec(const std::string& key) const {
  auto it = declared_.find(key);
  if (it == declared_.end()) throw std::logic_error(owner_ + ": reads undeclared parameter '" + key + "'");
  return *it->second;
}

double Params::parse_number(const std::string& key, const std::string& text) const {
  try {
    size_t end = 0;
    const double v = std::stod(text, &end);
    if (end != text.size() || !std::isfinite(v)) throw std::invalid_argument("trailing");
    return v;
  } catch (const std::exception&) {
    throw ConfigError(owner_ + ": params[\"" + key + "\"]: '" + text + "' is not a number");
  }
}

double Params::number(const std::string& key) const {
  const ParamSpec& s = spec(key);
  auto it = values_.find(key);
  return parse_number(key, it == values_.end() ? s.fallback : it->second);
}

double Params::number(const std::string& key, double fallback) const {
  spec(key);
  auto it = values_.find(key);
  return it == values_.end() ? fallback : parse_number(key, it->second);
}

long Params::integer(const std::string& key) const {
  const double v = number(key);
  if (std::floor(v) != v) throw ConfigError(owner_ + ": params[\"" + key + "\"]: must be a whole number");
  return static_cast<long>(v);
}

long Params::integer(const std::string& key, long fallback) const {
  const double v = number(key, static_cast<double>(fallback));
  if (std::floor(v) != v) throw ConfigError(owner_ + ": params[\"" + key + "\"]: must be a whole number");
  return static_cast<long>(v);
}

std::string Params::text(const std::string& key) const { return text(key, spec(key).fallback); }

std::string Params::text(const std::string& key, const std::string& fallback) const {
  spec(key);
  auto it = values_.find(key);
  return it == values_.end() ? fallback : it->second;
}

std::string describe(const PartSpec& part) {
  std::string out = fmt::format("  {} {}: {}\n", part.kind, part.name, part.doc);
  for (const ParamSpec& p : part.params) out += fmt::format("    {:<20} {:<16} {}\n", p.name, p.fallback, p.doc);
  return out;
}

}  // namespace pitwall
