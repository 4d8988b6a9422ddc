// An in-process transport for the tests: `size` ranks in one process, each a
// Communicator over shared mailboxes, so the master and its workers run in
// threads of one test (docs/design.md "Messages", "Faults"). Messages from
// one rank to another under one tag arrive in the order they were sent, as
// with MPI. A test injects faults by filtering a rank's outgoing payloads.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "proto/communicator.h"

namespace dpba::test_support {

// What a rank's Abort throws in every rank's thread (the process stays).
class InProcessAbort : public std::runtime_error {
 public:
  InProcessAbort(int code, const std::string& what)
      : std::runtime_error(what), code(code) {}
  int code;
};

class InProcessNetwork {
 public:
  explicit InProcessNetwork(int size);
  ~InProcessNetwork();
  InProcessNetwork(const InProcessNetwork&) = delete;
  InProcessNetwork& operator=(const InProcessNetwork&) = delete;

  int size() const { return static_cast<int>(ranks_.size()); }
  proto::Communicator& rank(int r);

  // Sees (and may change or empty) every payload `source` sends, with its
  // destination and tag, before it is delivered; an empty payload is still
  // delivered. Set before the ranks run.
  using SendFilter =
      std::function<void(int destination, proto::Tag tag, std::string* bytes)>;
  void SetSendFilter(int source, SendFilter filter);

  // Rank `r` has ended (its thread returned): a receive from it that finds
  // nothing queued fails with CommError instead of waiting forever, as
  // mpirun ends a job whose rank died.
  void Close(int r);

  // Ends the job: every waiting and later receive throws InProcessAbort.
  void Abort(int code);
  std::optional<int> abort_code() const;

 private:
  class Rank;
  struct Envelope {
    int source;
    proto::Tag tag;
    std::string bytes;
  };
  void Deliver(int source, int destination, proto::Tag tag, std::string bytes);
  std::string Take(int destination, int source, proto::Tag tag);

  std::vector<std::unique_ptr<Rank>> ranks_;
  std::vector<SendFilter> filters_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::deque<Envelope>> inbox_;  // per destination
  std::vector<bool> closed_;
  std::optional<int> abort_code_;
};

}  // namespace dpba::test_support
