// Little-endian binary serialisation for the model file. The reader never reads past the end:
// every Read returns false instead, so a truncated file is an error, not a crash.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

namespace lumitree {

static_assert(std::endian::native == std::endian::little, "model I/O assumes a little-endian host");

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutBytes(const void* data, size_t size) {
    bytes_.append(static_cast<const char*>(data), size);
  }
  const std::string& bytes() const { return bytes_; }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  bool Get(T* value) {
    static_assert(std::is_trivially_copyable_v<T>);
    return GetBytes(value, sizeof(T));
  }
  bool GetBytes(void* out, size_t size) {
    if (size > bytes_.size() - pos_) return false;
    std::memcpy(out, bytes_.data() + pos_, size);
    pos_ += size;
    return true;
  }
  size_t remaining() const { return bytes_.size() - pos_; }
  // Whether `count` records of `record_bytes` each are still unread; division, not
  // multiplication, so that a count read from a hostile file cannot overflow.
  bool Holds(uint64_t count, size_t record_bytes) const {
    return count <= remaining() / record_bytes;
  }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

}  // namespace lumitree
