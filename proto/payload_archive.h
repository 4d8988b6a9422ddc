// The input archive messages and checkpoints are read with: cereal's binary
// layout (what cereal::BinaryOutputArchive writes), read from a payload in
// place, where no length read from the payload is believed beyond the
// bytes that are left. A container that claims more elements than there
// are bytes behind it fails before anything is allocated, so that a corrupt
// or hostile payload costs at most a small multiple of its own size instead
// of ending the process for want of memory.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include <cereal/archives/binary.hpp>
#include <cereal/cereal.hpp>

namespace dpba::proto {

class PayloadInputArchive
    : public cereal::InputArchive<PayloadInputArchive,
                                  cereal::AllowEmptyClassElision> {
 public:
  PayloadInputArchive(const char* data, size_t size)
      : cereal::InputArchive<PayloadInputArchive,
                             cereal::AllowEmptyClassElision>(this),
        data_(data),
        size_(size) {}

  size_t consumed() const { return offset_; }
  size_t remaining() const { return size_ - offset_; }

  // Throws cereal::Exception when fewer than `size` bytes are left.
  void LoadBytes(void* destination, size_t size) {
    if (size > remaining()) {
      throw cereal::Exception("needs " + std::to_string(size) +
                              " bytes at offset " + std::to_string(offset_) +
                              ", " + std::to_string(remaining()) + " left");
    }
    if (size > 0) std::memcpy(destination, data_ + offset_, size);
    offset_ += size;
  }

 private:
  const char* data_;
  size_t size_;
  size_t offset_ = 0;
};

template <class T>
std::enable_if_t<std::is_arithmetic_v<T>> CEREAL_LOAD_FUNCTION_NAME(
    PayloadInputArchive& ar, T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    // A byte other than 0 or 1 is no bool (reading it as one is undefined).
    uint8_t byte = 0;
    ar.LoadBytes(&byte, sizeof(byte));
    if (byte > 1) {
      throw cereal::Exception("a bool of value " + std::to_string(byte) +
                              " at offset " +
                              std::to_string(ar.consumed() - 1));
    }
    value = byte == 1;
  } else {
    ar.LoadBytes(&value, sizeof(value));
  }
}

template <class T>
void CEREAL_SERIALIZE_FUNCTION_NAME(PayloadInputArchive& ar,
                                    cereal::NameValuePair<T>& pair) {
  ar(pair.value);
}

// Every element of a container takes at least one byte of the payload.
template <class T>
void CEREAL_SERIALIZE_FUNCTION_NAME(PayloadInputArchive& ar,
                                    cereal::SizeTag<T>& tag) {
  uint64_t size = 0;
  ar.LoadBytes(&size, sizeof(size));
  if (size > ar.remaining()) {
    throw cereal::Exception("a length of " + std::to_string(size) + " with " +
                            std::to_string(ar.remaining()) + " bytes left");
  }
  tag.size = static_cast<std::remove_reference_t<T>>(size);
}

template <class T>
void CEREAL_LOAD_FUNCTION_NAME(PayloadInputArchive& ar,
                               cereal::BinaryData<T>& data) {
  ar.LoadBytes(data.data, static_cast<size_t>(data.size));
}

}  // namespace dpba::proto

CEREAL_REGISTER_ARCHIVE(dpba::proto::PayloadInputArchive)

// Its output archive is cereal's binary one, whose own input archive stays
// cereal::BinaryInputArchive (so only this direction is declared).
namespace cereal::traits::detail {
template <>
struct get_output_from_input<dpba::proto::PayloadInputArchive> {
  using type = cereal::BinaryOutputArchive;
};
}  // namespace cereal::traits::detail
