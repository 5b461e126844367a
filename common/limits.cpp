#include "common/limits.h"

#include <cmath>
#include <sstream>

#include "proto/limits.pb.h"

namespace pitwall {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

bool is_number(const FieldDescriptor& f) {
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_UINT64:
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT:
      return true;
    default:
      return false;
  }
}

// Element `index` of a repeated field (-1: a singular field) as a double.
double number(const Message& m, const FieldDescriptor& f, int index) {
  const Reflection& r = *m.GetReflection();
  const bool rep = index >= 0;
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      return rep ? r.GetRepeatedInt32(m, &f, index) : r.GetInt32(m, &f);
    case FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r.GetRepeatedInt64(m, &f, index) : r.GetInt64(m, &f));
    case FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r.GetRepeatedUInt32(m, &f, index) : r.GetUInt32(m, &f);
    case FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r.GetRepeatedUInt64(m, &f, index) : r.GetUInt64(m, &f));
    case FieldDescriptor::CPPTYPE_FLOAT:
      return rep ? r.GetRepeatedFloat(m, &f, index) : r.GetFloat(m, &f);
    default:
      return rep ? r.GetRepeatedDouble(m, &f, index) : r.GetDouble(m, &f);
  }
}

std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string range_text(const proto::Range& range) {
  return "[" + (range.has_min() ? show(range.min()) : std::string("-inf")) + ", " +
         (range.has_max() ? show(range.max()) : std::string("inf")) + "]";
}

std::optional<std::string> check_number(double v, const proto::Range& range, const std::string& path) {
  const bool ok = std::isfinite(v) && (!range.has_min() || v >= range.min()) && (!range.has_max() || v <= range.max());
  if (ok) return std::nullopt;
  return path + ": " + show(v) + " is outside " + range_text(range);
}

std::optional<std::string> check_message(const Message& m, const std::string& prefix);

std::optional<std::string> check_field(const Message& m, const FieldDescriptor& f, const std::string& path) {
  const proto::Range& range = f.options().GetExtension(proto::range);
  if (f.is_repeated()) {
    const int n = m.GetReflection()->FieldSize(m, &f);
    if (range.has_max_count() && static_cast<uint32_t>(n) > range.max_count())
      return path + ": " + std::to_string(n) + " entries, at most " + std::to_string(range.max_count()) + " allowed";
    for (int i = 0; i < n; ++i) {
      const std::string at = path + "[" + std::to_string(i) + "]";
      std::optional<std::string> bad;
      if (f.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE)
        bad = check_message(m.GetReflection()->GetRepeatedMessage(m, &f, i), at);
      else if (is_number(f))
        bad = check_number(number(m, f, i), range, at);
      if (bad) return bad;
    }
    return std::nullopt;
  }
  if (f.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE)
    return check_message(m.GetReflection()->GetMessage(m, &f), path);
  if (is_number(f)) return check_number(number(m, f, -1), range, path);
  return std::nullopt;
}

std::optional<std::string> check_message(const Message& m, const std::string& prefix) {
  const Descriptor& d = *m.GetDescriptor();
  for (int i = 0; i < d.field_count(); ++i) {
    const FieldDescriptor& f = *d.field(i);
    const bool set = f.is_repeated() || m.GetReflection()->HasField(m, &f);
    if (!set && f.real_containing_oneof()) continue;               // the other choice of a oneof
    if (!set && is_number(f) && !f.has_default_value()) continue;  // unset: the reader derives it
    if (auto bad = check_field(m, f, prefix.empty() ? f.name() : prefix + "." + f.name())) return bad;
  }
  return std::nullopt;
}

void collect_unranged(const Descriptor& d, const std::string& prefix, std::vector<std::string>& out, int depth) {
  if (depth > 8) return;  // recursive types: deep enough to have seen every field
  for (int i = 0; i < d.field_count(); ++i) {
    const FieldDescriptor& f = *d.field(i);
    const std::string path = prefix.empty() ? f.name() : prefix + "." + f.name();
    const proto::Range& range = f.options().GetExtension(proto::range);
    if (f.is_repeated() && !range.has_max_count()) out.push_back(path + " (max_count)");
    if (f.is_map()) continue;  // string keys and values here; the count is what matters
    if (f.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE)
      collect_unranged(*f.message_type(), path, out, depth + 1);
    else if (is_number(f) && !range.has_min() && !range.has_max())
      out.push_back(path);
  }
}

}  // namespace

std::optional<std::string> range_violation(const Message& msg) { return check_message(msg, ""); }

std::vector<std::string> fields_without_range(const Descriptor& type) {
  std::vector<std::string> out;
  collect_unranged(type, "", out, 0);
  return out;
}

}  // namespace pitwall
