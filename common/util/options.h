// Options structs and their YAML form (docs/design.md "Options").
//
// Every component's XxxOptions has in-class defaults, a comment per field,
//   template <class Visitor> void VisitFields(Visitor& v) {
//     v("key", &field, "unit, range, meaning"); ...
//   }
//   bool Check(std::string* why) const;
// Fields are bool, int, int64_t, double, std::string, std::vector<double>,
// an enum with ToString/FromString overloads found by ADL, or a nested
// options struct (a YAML mapping). LoadOptions rejects unknown keys, wrong
// types and failed Check() with an InputError naming file, line and key.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "common/util/error.h"
#include "common/util/file_util.h"

namespace dpba {

// The 1-based line of a YAML node, 0 when unknown.
inline int YamlLine(const YAML::Node& node) {
  return node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
}

// Runs options.Check(); on failure throws an InputError naming `file`,
// `line` and `section` (the dotted key of the section, "" at the top).
template <class Options>
void CheckOptions(const Options& options, const std::string& file, int line,
                  const std::string& section) {
  std::string why;
  if (!options.Check(&why)) {
    ThrowInputError(file, line, section.empty() ? "config" : section, why);
  }
}

// Reads a scalar node into *value (bool, numbers, strings, and enums with
// FromString found by ADL); throws an InputError naming file, line and key on
// a wrong type, an unknown enum value or a non-finite number.
template <class T>
void ReadYamlScalar(const YAML::Node& node, const std::string& file,
                    const std::string& key, T* value) {
  if (!node.IsScalar()) {
    ThrowInputError(file, YamlLine(node), key, "expected a scalar value");
  }
  if constexpr (std::is_same_v<T, std::string>) {
    *value = node.Scalar();
  } else if constexpr (std::is_enum_v<T>) {
    if (!FromString(node.Scalar(), value)) {
      ThrowInputError(file, YamlLine(node), key,
                      "unknown value '" + node.Scalar() + "'");
    }
  } else {
    try {
      *value = node.as<T>();
    } catch (const YAML::Exception&) {
      const char* type = std::is_same_v<T, bool>       ? "a boolean"
                         : std::is_floating_point_v<T> ? "a number"
                                                       : "an integer";
      ThrowInputError(
          file, YamlLine(node), key,
          std::string("expected ") + type + ", got '" + node.Scalar() + "'");
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(*value)) {
        ThrowInputError(file, YamlLine(node), key, "must be finite");
      }
    }
  }
}

namespace options_internal {

// Detects `VisitFields` by a probe visitor that accepts anything.
struct ProbeVisitor {
  template <class F>
  void operator()(const char*, F*, const char*) {}
};

}  // namespace options_internal

// True for an options struct (one with VisitFields): what visitors recurse
// into, as a nested mapping.
template <class T, class = void>
struct HasVisitFields : std::false_type {};
template <class T>
struct HasVisitFields<T, std::void_t<decltype(std::declval<T&>().VisitFields(
                             std::declval<options_internal::ProbeVisitor&>()))>>
    : std::true_type {};

namespace options_internal {

class LoadVisitor {
 public:
  // `given`, when not null, receives the full key of every leaf field the
  // node sets.
  LoadVisitor(const YAML::Node& node, std::string file, std::string prefix,
              std::vector<std::string>* given)
      : node_(node),
        file_(std::move(file)),
        prefix_(std::move(prefix)),
        given_(given) {}

  template <class F>
  void operator()(const char* name, F* field, const char* /*description*/) {
    known_.push_back(name);
    const YAML::Node child = node_[name];
    if (!child) return;
    const std::string key = prefix_ + name;
    if constexpr (HasVisitFields<F>::value) {
      if (!child.IsMap()) {
        ThrowInputError(file_, YamlLine(child), key, "expected a mapping");
      }
      LoadVisitor nested(child, file_, key + ".", given_);
      field->VisitFields(nested);
      nested.RejectUnknownKeys();
      CheckOptions(*field, file_, YamlLine(child), key);
    } else if constexpr (std::is_same_v<F, std::vector<double>>) {
      if (given_) given_->push_back(key);
      if (!child.IsSequence()) {
        ThrowInputError(file_, YamlLine(child), key, "expected a list");
      }
      field->clear();
      for (size_t i = 0; i < child.size(); ++i) {
        double x = 0.0;
        ReadYamlScalar(child[i], file_, key + "[" + std::to_string(i) + "]",
                       &x);
        field->push_back(x);
      }
    } else {
      if (given_) given_->push_back(key);
      ReadYamlScalar(child, file_, key, field);
    }
  }

  void RejectUnknownKeys() const {
    for (const auto& entry : node_) {
      const std::string name = entry.first.Scalar();
      bool found = false;
      for (const std::string& k : known_) found = found || k == name;
      if (!found) {
        std::string expected;
        for (const std::string& k : known_) {
          expected += (expected.empty() ? "" : ", ") + k;
        }
        ThrowInputError(file_, YamlLine(entry.first), prefix_ + name,
                        "unknown key (expected one of: " + expected + ")");
      }
    }
  }

 private:
  const YAML::Node& node_;
  std::string file_;
  std::string prefix_;
  std::vector<std::string>* given_;
  std::vector<std::string> known_;
};

// A field's value as the effective config writes it.
template <class F>
std::string FieldText(const F& field) {
  if constexpr (std::is_enum_v<F>) {
    return ToString(field);
  } else if constexpr (std::is_same_v<F, std::vector<double>>) {
    std::string text = "[";
    for (size_t i = 0; i < field.size(); ++i) {
      text += (i ? ", " : "") + FormatDouble(field[i]);
    }
    return text + "]";
  } else if constexpr (std::is_same_v<F, bool>) {
    return field ? "true" : "false";
  } else if constexpr (std::is_floating_point_v<F>) {
    return FormatDouble(field);
  } else if constexpr (std::is_same_v<F, std::string>) {
    return field.empty() ? "(none)" : field;
  } else {
    return std::to_string(field);
  }
}

// Collects "key  default  description" rows of every leaf field.
class HelpVisitor {
 public:
  struct Row {
    std::string key, value, description;
  };
  explicit HelpVisitor(std::string prefix, std::vector<Row>* rows)
      : prefix_(std::move(prefix)), rows_(rows) {}

  template <class F>
  void operator()(const char* name, F* field, const char* description) {
    if constexpr (HasVisitFields<F>::value) {
      HelpVisitor nested(prefix_ + name + ".", rows_);
      field->VisitFields(nested);
    } else {
      rows_->push_back({prefix_ + name, FieldText(*field), description});
    }
  }

 private:
  std::string prefix_;
  std::vector<Row>* rows_;
};

class SaveVisitor {
 public:
  explicit SaveVisitor(YAML::Emitter* out) : out_(out) {}

  template <class F>
  void operator()(const char* name, F* field, const char* description) {
    *out_ << YAML::Key << name;
    if constexpr (HasVisitFields<F>::value) {
      *out_ << YAML::Value << YAML::BeginMap;
      field->VisitFields(*this);
      *out_ << YAML::EndMap;
    } else {
      *out_ << YAML::Value;
      if constexpr (std::is_enum_v<F>) {
        *out_ << ToString(*field);
      } else if constexpr (std::is_same_v<F, std::vector<double>>) {
        *out_ << YAML::Flow << *field;
      } else if constexpr (std::is_floating_point_v<F>) {
        *out_ << FormatDouble(*field);
      } else {
        *out_ << *field;
      }
      *out_ << YAML::Comment(description);
    }
  }

 private:
  YAML::Emitter* out_;
};

// Sets root[path[i]][path[i+1]]... = value, creating mappings on the way.
inline void SetPath(YAML::Node node, const std::vector<std::string>& path,
                    size_t i, const YAML::Node& value) {
  if (i + 1 == path.size()) {
    node[path[i]] = value;
    return;
  }
  if (!node[path[i]].IsMap()) node[path[i]] = YAML::Node(YAML::NodeType::Map);
  SetPath(node[path[i]], path, i + 1, value);
}

}  // namespace options_internal

// Loads the keys of `node` into `options`; every nested section runs its
// Check() once its keys are read, `options` itself does not (LoadOptions).
// `file` and `prefix` ("section.") only shape the error messages.
// `given_keys`, when not null, receives the full key of every field set.
template <class Options>
void LoadFields(const YAML::Node& node, const std::string& file,
                const std::string& prefix, Options* options,
                std::vector<std::string>* given_keys = nullptr) {
  if (!node.IsMap()) {
    ThrowInputError(file, YamlLine(node), prefix, "expected a mapping");
  }
  options_internal::LoadVisitor visitor(node, file, prefix, given_keys);
  options->VisitFields(visitor);
  visitor.RejectUnknownKeys();
}

// LoadFields, then options->Check().
template <class Options>
void LoadOptions(const YAML::Node& node, const std::string& file,
                 const std::string& prefix, Options* options,
                 std::vector<std::string>* given_keys = nullptr) {
  LoadFields(node, file, prefix, options, given_keys);
  CheckOptions(*options, file, YamlLine(node),
               prefix.empty() ? "" : prefix.substr(0, prefix.size() - 1));
}

// "a.b.c=value" overrides (value parsed as YAML) as one YAML mapping.
// `source` names where they came from (e.g. "command line").
inline YAML::Node OverridesToYaml(const std::vector<std::string>& assignments,
                                  const std::string& source) {
  YAML::Node root(YAML::NodeType::Map);
  for (const std::string& assignment : assignments) {
    const size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0) {
      ThrowInputError(source, 0, assignment, "expected key=value");
    }
    YAML::Node value;
    try {
      value = YAML::Load(assignment.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      ThrowInputError(source, 0, assignment.substr(0, eq), e.what());
    }
    std::vector<std::string> path;
    std::stringstream key(assignment.substr(0, eq));
    for (std::string part; std::getline(key, part, '.');) path.push_back(part);
    options_internal::SetPath(root, path, 0, value);
  }
  return root;
}

// Applies "a.b.c=value" overrides to `options`, then runs Check().
template <class Options>
void ApplyOverrides(const std::vector<std::string>& assignments,
                    const std::string& source, Options* options,
                    std::vector<std::string>* given_keys = nullptr) {
  LoadOptions(OverridesToYaml(assignments, source), source, "", options,
              given_keys);
}

// The options as YAML, every field written out with its description.
template <class Options>
std::string OptionsToYaml(Options& options) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  options_internal::SaveVisitor visitor(&out);
  options.VisitFields(visitor);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

// For Check(): true when `ok`; otherwise false, with "<key> must be <rule>,
// got <value>" in *why, so that every rejection names the key and value.
template <class T>
bool CheckField(bool ok, const std::string& key, const std::string& rule,
                const T& value, std::string* why) {
  if (ok) return true;
  *why =
      key + " must be " + rule + ", got " + options_internal::FieldText(value);
  return false;
}

// A key and its value as CheckFields reports them: "<key> <value>".
struct FieldValue {
  template <class T>
  FieldValue(const std::string& key, const T& value)
      : text(key + " " + options_internal::FieldText(value)) {}
  std::string text;
};

// For Check() of a rule that relates several fields: true when `ok`;
// otherwise false, with "<key> <value>, ... and <key> <value>: need <rule>"
// in *why, e.g. CheckFields(min <= max, {{"min", min}, {"max", max}},
// "min <= max", why).
inline bool CheckFields(bool ok, std::initializer_list<FieldValue> fields,
                        const std::string& rule, std::string* why) {
  if (ok) return true;
  std::string named;
  size_t i = 0;
  for (const FieldValue& field : fields) {
    if (i > 0) named += i + 1 == fields.size() ? " and " : ", ";
    named += field.text;
    ++i;
  }
  *why = named + ": need " + rule;
  return false;
}

// Every leaf key of the options with its default (the value in `options`)
// and its description, one per line, aligned: the reference that --help
// prints and docs/config.md holds.
template <class Options>
std::string OptionsHelp(Options& options) {
  std::vector<options_internal::HelpVisitor::Row> rows;
  options_internal::HelpVisitor visitor("", &rows);
  options.VisitFields(visitor);
  size_t key_width = 0, value_width = 0;
  for (const auto& row : rows) {
    key_width = std::max(key_width, row.key.size());
    value_width = std::max(value_width, row.value.size());
  }
  std::string text;
  for (const auto& row : rows) {
    text += "  " + row.key + std::string(key_width - row.key.size() + 2, ' ') +
            row.value + std::string(value_width - row.value.size() + 2, ' ') +
            row.description + "\n";
  }
  return text;
}

// The same as a Markdown table (| key | default | meaning |).
template <class Options>
std::string OptionsMarkdownTable(Options& options) {
  std::vector<options_internal::HelpVisitor::Row> rows;
  options_internal::HelpVisitor visitor("", &rows);
  options.VisitFields(visitor);
  const auto escaped = [](const std::string& cell) {
    std::string out;
    for (char c : cell)
      out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  };
  std::string text = "| key | default | meaning |\n| --- | --- | --- |\n";
  for (const auto& row : rows) {
    text += "| `" + row.key + "` | `" + escaped(row.value) + "` | " +
            escaped(row.description) + " |\n";
  }
  return text;
}

}  // namespace dpba
