// Controller parameters (KartConfig.params), declared by the parts that read
// them. Each part (a planner, a tracker, a target source, a reflex...) has a
// PartSpec: its name, one line of doc and a table of its parameters (name,
// default, one line of doc). A controller is registered with the parts it is
// built from (agents/controller.h); its Params accept exactly the keys those
// parts declare (any other key is a ConfigError, so a misspelt key is an
// error, not silence) and read each default from its table, so a default is
// written once and `pitwall-agent --list-controllers` prints it.
//
// A part's PartSpec is a namespace-scope constant (`const PartSpec kXPart`,
// as OpenSpiel declares its GameTypes). Registrations and other translation
// units take its address only and read it once main has started, so the
// order in which translation units initialise does not matter.
#pragma once

#include <google/protobuf/map.h>

#include <map>
#include <string>
#include <vector>

namespace pitwall {

struct ParamSpec {
  std::string name;
  // The default: a value, or (for a default taken from the race) what it is,
  // e.g. "top speed"; the part then passes the value when it reads the key.
  std::string fallback;
  std::string doc;
};

struct PartSpec {
  std::string kind;  // planner, tracker, targets, reflex, racing line
  std::string name;
  std::string doc;
  std::vector<ParamSpec> params;
};

// `part` with `more` parameters appended (a table a part shares, such as
// the pursuit profile's).
PartSpec with_params(PartSpec part, const std::vector<ParamSpec>& more);

// A numeric default as text, exactly (the shortest text that reads back as v).
std::string num(double v);

class Params {
 public:
  // Throws ConfigError ("<owner>: unknown parameter(s): ...") for keys no part
  // declares, std::logic_error when two parts declare one key.
  Params(const google::protobuf::Map<std::string, std::string>& values, std::string owner,
         const std::vector<const PartSpec*>& parts);

  // The value of a declared key, else its declared default (a number).
  double number(const std::string& key) const;
  long integer(const std::string& key) const;
  std::string text(const std::string& key) const;
  // The same with a default that depends on the race (declared as a description).
  double number(const std::string& key, double fallback) const;
  long integer(const std::string& key, long fallback) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  // Whether one of the controller's parts declares `key`.
  bool declares(const std::string& key) const { return declared_.count(key) != 0; }
  const std::string& owner() const { return owner_; }

 private:
  const ParamSpec& spec(const std::string& key) const;  // std::logic_error when undeclared
  double parse_number(const std::string& key, const std::string& text) const;

  std::map<std::string, std::string> values_;
  std::map<std::string, const ParamSpec*> declared_;
  std::string owner_;
};

// The parts' parameter tables as text (for --list-controllers), two spaces in.
std::string describe(const PartSpec& part);

}  // namespace pitwall
