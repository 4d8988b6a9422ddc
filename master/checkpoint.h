// dpba's checkpoint file (docs/design.md "Checkpoints"): the run's config as
// YAML and a DpbaCheckpoint, written atomically into the output's staging
// folder every dpba.checkpoint_every outer iterations and read back by
// `dpba_master CONFIG --resume`.
#pragma once

#include <string>

#include "master/dpba.h"

namespace dpba {

// The checkpoint's file name in the staging folder.
constexpr char kCheckpointFile[] = "dpba_checkpoint.bin";

// Writes `checkpoint` and the config it was made with to `path`
// (WriteFileAtomic: a crash while writing keeps the previous checkpoint).
void WriteCheckpoint(const std::string& path, const std::string& config_yaml,
                     const DpbaCheckpoint& checkpoint);

// Reads what WriteCheckpoint wrote; throws InputError naming the file when
// it is missing, of another format version, or does not decode.
DpbaCheckpoint ReadCheckpoint(const std::string& path,
                              std::string* config_yaml);

// The first key (dotted, e.g. "dpba.consensus.beta") whose value differs
// between two YAML configs, with both values ("dpba.consensus.beta: 1.2 in
// the checkpoint, 1.1 now"); "" when they are the same.
std::string ConfigDifference(const std::string& checkpoint_yaml,
                             const std::string& current_yaml);

}  // namespace dpba
