#include "tests/support/in_process_comm.h"

#include <algorithm>

namespace dpba::test_support {

class InProcessNetwork::Rank final : public proto::Communicator {
 public:
  Rank(InProcessNetwork* network, int rank)
      : Communicator(rank, network->size()), network_(network) {}

  [[noreturn]] void Abort(int code) override {
    network_->Abort(code);
    throw InProcessAbort(code, "rank " + std::to_string(rank()) +
                                   " aborted the job with code " +
                                   std::to_string(code));
  }

  void SendBytes(const std::string& bytes, int destination,
                 proto::Tag tag) override {
    CheckRank(destination);
    std::string payload = bytes;
    if (network_->filters_[rank()]) {
      network_->filters_[rank()](destination, tag, &payload);
    }
    CountSent(static_cast<int64_t>(payload.size()));
    network_->Deliver(rank(), destination, tag, std::move(payload));
  }

  std::string RecvBytes(int source, proto::Tag tag) override {
    CheckRank(source);
    std::string bytes = network_->Take(rank(), source, tag);
    CountReceived(static_cast<int64_t>(bytes.size()));
    return bytes;
  }

 private:
  void CheckRank(int other) const {
    if (other < 0 || other >= size()) {
      throw proto::CommError("rank " + std::to_string(other) + " of " +
                             std::to_string(size()));
    }
  }

  InProcessNetwork* network_;
};

InProcessNetwork::InProcessNetwork(int size)
    : filters_(size), inbox_(size), closed_(size, false) {
  // Rank's constructor reads size() from ranks_, so it is sized first.
  ranks_.resize(size);
  for (int r = 0; r < size; ++r) ranks_[r] = std::make_unique<Rank>(this, r);
}

InProcessNetwork::~InProcessNetwork() = default;

proto::Communicator& InProcessNetwork::rank(int r) { return *ranks_.at(r); }

void InProcessNetwork::SetSendFilter(int source, SendFilter filter) {
  filters_.at(source) = std::move(filter);
}

void InProcessNetwork::Close(int r) {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_.at(r) = true;
  changed_.notify_all();
}

void InProcessNetwork::Abort(int code) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!abort_code_) abort_code_ = code;
  changed_.notify_all();
}

std::optional<int> InProcessNetwork::abort_code() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return abort_code_;
}

void InProcessNetwork::Deliver(int source, int destination, proto::Tag tag,
                               std::string bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  inbox_[destination].push_back({source, tag, std::move(bytes)});
  changed_.notify_all();
}

std::string InProcessNetwork::Take(int destination, int source,
                                   proto::Tag tag) {
  std::unique_lock<std::mutex> lock(mutex_);
  std::deque<Envelope>& inbox = inbox_[destination];
  while (true) {
    if (abort_code_) {
      throw InProcessAbort(*abort_code_, "the job was aborted with code " +
                                             std::to_string(*abort_code_));
    }
    const auto found = std::find_if(
        inbox.begin(), inbox.end(),
        [&](const Envelope& e) { return e.source == source && e.tag == tag; });
    if (found != inbox.end()) {
      std::string bytes = std::move(found->bytes);
      inbox.erase(found);
      return bytes;
    }
    if (closed_[source]) {
      throw proto::CommError(proto::DescribeOrigin(source, tag) + ": rank " +
                             std::to_string(source) + " has ended");
    }
    changed_.wait(lock);
  }
}

}  // namespace dpba::test_support
