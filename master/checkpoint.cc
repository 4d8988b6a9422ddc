#include "master/checkpoint.h"

#include <cstring>
#include <exception>
#include <map>
#include <set>

#include <yaml-cpp/yaml.h>
#include <cereal/archives/binary.hpp>
#include <cereal/types/optional.hpp>
#include <cereal/types/string.hpp>
#include <cereal/types/vector.hpp>

#include "common/util/error.h"
#include "common/util/file_util.h"
#include "proto/communicator.h"
#include "proto/serialize.h"

namespace dpba {

template <class Archive>
void serialize(Archive& ar, CopyDual& dual) {
  for (int k = 0; k < dual.R.size(); ++k) ar(dual.R.data()[k]);
  for (int k = 0; k < dual.t.size(); ++k) ar(dual.t.data()[k]);
  ar(dual.a, dual.b);
}

template <class Archive>
void serialize(Archive& ar, ConsensusResidual& residual) {
  ar(residual.rotation, residual.translation);
}

template <class Archive>
void serialize(Archive& ar, DpbaIterationRecord& r) {
  ar(r.iteration, r.level, r.global_cost, r.local_cost, r.rho_rotation,
     r.time_seconds, r.slowest_local_cpu_seconds, r.consensus_seconds,
     r.local_wall_seconds, r.preprocessor_seconds, r.num_scale_fallbacks,
     r.local_iterations, r.successful_local_steps, r.clusters_without_step,
     r.consensus_residual, r.ate_rmse);
}

template <class Archive>
void serialize(Archive& ar, DpbaCheckpoint& c) {
  ar(c.next_iteration, c.level, c.iterations_at_level, c.level_converged,
     c.level_costs, c.initial_global_cost, c.num_scale_fallbacks, c.state,
     c.gauges, c.duals, c.clusters, c.iterations);
}

namespace {

// The file starts with these 8 bytes, then the format version.
constexpr char kMagic[] = "DPBACKPT";
constexpr uint32_t kFormatVersion = 1;

struct CheckpointFile {
  uint32_t format_version = kFormatVersion;
  // The messages' protocol: the cluster states are theirs.
  uint32_t protocol_version = proto::kProtocolVersion;
  std::string config_yaml;
  DpbaCheckpoint checkpoint;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(format_version, protocol_version, config_yaml, checkpoint);
  }
};

// Scalars by dotted key; sequences and maps flattened.
void Flatten(const YAML::Node& node, const std::string& key,
             std::map<std::string, std::string>* values) {
  if (node.IsMap()) {
    for (const auto& entry : node) {
      const std::string name = entry.first.as<std::string>();
      Flatten(entry.second, key.empty() ? name : key + "." + name, values);
    }
  } else if (node.IsSequence()) {
    for (size_t n = 0; n < node.size(); ++n) {
      Flatten(node[n], key + "[" + std::to_string(n) + "]", values);
    }
  } else {
    (*values)[key] = node.IsScalar() ? node.Scalar() : "";
  }
}

}  // namespace

void WriteCheckpoint(const std::string& path, const std::string& config_yaml,
                     const DpbaCheckpoint& checkpoint) {
  CheckpointFile file;
  file.config_yaml = config_yaml;
  file.checkpoint = checkpoint;
  WriteFileAtomic(path, std::string(kMagic, 8) + proto::Serialize(file));
}

DpbaCheckpoint ReadCheckpoint(const std::string& path,
                              std::string* config_yaml) {
  const std::string bytes = ReadFileBytes(path);
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    ThrowInputError(path, 0, "", "not a dpba checkpoint");
  }
  CheckpointFile file;
  try {
    file = proto::Deserialize<CheckpointFile>(bytes.substr(8));
  } catch (const std::exception& e) {
    ThrowInputError(path, 0, "",
                    std::string("the checkpoint does not decode: ") + e.what());
  }
  if (file.format_version != kFormatVersion ||
      file.protocol_version != proto::kProtocolVersion) {
    ThrowInputError(path, 0, "",
                    "checkpoint format " + std::to_string(file.format_version) +
                        ", protocol " + std::to_string(file.protocol_version) +
                        "; this dpba_master writes format " +
                        std::to_string(kFormatVersion) + ", protocol " +
                        std::to_string(proto::kProtocolVersion));
  }
  *config_yaml = std::move(file.config_yaml);
  return std::move(file.checkpoint);
}

std::string ConfigDifference(const std::string& checkpoint_yaml,
                             const std::string& current_yaml) {
  std::map<std::string, std::string> before, now;
  Flatten(YAML::Load(checkpoint_yaml), "", &before);
  Flatten(YAML::Load(current_yaml), "", &now);
  std::set<std::string> keys;
  for (const auto& [key, value] : before) keys.insert(key);
  for (const auto& [key, value] : now) keys.insert(key);
  for (const std::string& key : keys) {
    const auto a = before.find(key), b = now.find(key);
    const std::string old_value = a == before.end() ? "(unset)" : a->second;
    const std::string new_value = b == now.end() ? "(unset)" : b->second;
    if (old_value != new_value) {
      return key + ": " + old_value + " in the checkpoint, " + new_value +
             " now";
    }
  }
  return "";
}

}  // namespace dpba
