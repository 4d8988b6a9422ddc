#include "proto/messages.h"

namespace dpba::proto {

std::string ToString(Tag tag) {
  switch (tag) {
    case Tag::kControl:
      return "control";
    case Tag::kWorkerReport:
      return "worker_report";
  }
  return "unknown";
}

}  // namespace dpba::proto
