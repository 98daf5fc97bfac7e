/// \file byte_order.h
/// \brief Byte swapping and bounds-checked little/big-endian reads from a byte buffer, for the
/// binary file readers (NIfTI, MetaImage, INRIMAGE, VTK, PLY, STL ...).
///
/// Header-only and allocation-free. Reads copy through std::memcpy (no alignment assumptions,
/// no strict-aliasing violations); out-of-bounds reads throw Format_error naming the buffer.
#pragma once

#include <cgal_vasc/core/exceptions.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

namespace cgal_vasc::io {

enum class Endian { little, big };

/// \brief Byte order of the machine running the code.
inline constexpr Endian native_endian =
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    Endian::big;
#else
    Endian::little;
#endif

inline constexpr std::uint16_t byte_swap(std::uint16_t v) { return static_cast<std::uint16_t>((v >> 8) | (v << 8)); }
inline constexpr std::uint32_t byte_swap(std::uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0x0000ff00u) | ((v << 8) & 0x00ff0000u) | (v << 24);
}
inline constexpr std::uint64_t byte_swap(std::uint64_t v) {
  return (std::uint64_t(byte_swap(std::uint32_t(v))) << 32) | byte_swap(std::uint32_t(v >> 32));
}

/// \brief Reverses the bytes of any trivially copyable value of size 1, 2, 4 or 8
/// (integers, float, double).
template <class T>
T byte_swapped(T value) {
  static_assert(std::is_trivially_copyable_v<T>, "byte_swapped needs a trivially copyable type");
  static_assert(sizeof(T) == 1 || sizeof(T) == 2 || sizeof(T) == 4 || sizeof(T) == 8, "unsupported size");
  if constexpr (sizeof(T) == 1) {
    return value;
  } else {
    using U = std::conditional_t<sizeof(T) == 2, std::uint16_t, std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;
    U u;
    std::memcpy(&u, &value, sizeof(T));
    u = byte_swap(u);
    std::memcpy(&value, &u, sizeof(T));
    return value;
  }
}

/// \brief Reverses, in place, the bytes of `count` consecutive elements of `element_size` bytes
/// (1, 2, 4 or 8; 1 is a no-op). Runs at memory speed (the compiler vectorises the loops).
inline void byte_swap_in_place(void* data, std::size_t count, std::size_t element_size) {
  auto* p = static_cast<unsigned char*>(data);
  switch (element_size) {
  case 1: return;
  case 2:
    for (std::size_t n = 0; n < count; ++n, p += 2) {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      v = byte_swap(v);
      std::memcpy(p, &v, 2);
    }
    return;
  case 4:
    for (std::size_t n = 0; n < count; ++n, p += 4) {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      v = byte_swap(v);
      std::memcpy(p, &v, 4);
    }
    return;
  case 8:
    for (std::size_t n = 0; n < count; ++n, p += 8) {
      std::uint64_t v;
      std::memcpy(&v, p, 8);
      v = byte_swap(v);
      std::memcpy(p, &v, 8);
    }
    return;
  default:
    throw Invalid_input("byte_swap_in_place: element size " + std::to_string(element_size) +
                        " is not 1, 2, 4 or 8");
  }
}

/// \brief Converts, in place, `count` elements stored in byte order `stored` to the native order.
inline void to_native_in_place(void* data, std::size_t count, std::size_t element_size, Endian stored) {
  if (stored != native_endian)
    byte_swap_in_place(data, count, element_size);
}

/// \brief Reads a T stored in byte order `order` at `offset` of `buffer`.
/// \throw Format_error "<what>: truncated: need N bytes at offset O, have S" when out of bounds.
template <class T>
T read_value(std::string_view buffer, std::size_t offset, Endian order, const std::string& what) {
  static_assert(std::is_trivially_copyable_v<T>, "read_value needs a trivially copyable type");
  if (offset > buffer.size() || buffer.size() - offset < sizeof(T))
    throw Format_error(what + ": truncated: need " + std::to_string(sizeof(T)) + " bytes at offset " +
                       std::to_string(offset) + ", the data has " + std::to_string(buffer.size()));
  T v;
  std::memcpy(&v, buffer.data() + offset, sizeof(T));
  if (order != native_endian)
    v = byte_swapped(v);
  return v;
}
template <class T>
T read_le(std::string_view buffer, std::size_t offset, const std::string& what) {
  return read_value<T>(buffer, offset, Endian::little, what);
}
template <class T>
T read_be(std::string_view buffer, std::size_t offset, const std::string& what) {
  return read_value<T>(buffer, offset, Endian::big, what);
}

/// \brief Appends the bytes of `value` in byte order `order` to `out`.
template <class T>
void append_value(std::string& out, T value, Endian order) {
  static_assert(std::is_trivially_copyable_v<T>, "append_value needs a trivially copyable type");
  if (order != native_endian)
    value = byte_swapped(value);
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

/// \brief A cursor over a byte buffer: sequential bounds-checked reads in a fixed byte order.
class Byte_reader {
public:
  Byte_reader(std::string_view buffer, Endian order, std::string what)
      : m_buffer(buffer), m_order(order), m_what(std::move(what)) {}

  template <class T>
  T read() {
    const T v = read_value<T>(m_buffer, m_position, m_order, m_what);
    m_position += sizeof(T);
    return v;
  }
  /// \brief The next `n` bytes as a view into the buffer. \throw Format_error if fewer remain.
  std::string_view bytes(std::size_t n) {
    require(n);
    const std::string_view v = m_buffer.substr(m_position, n);
    m_position += n;
    return v;
  }
  void skip(std::size_t n) {
    require(n);
    m_position += n;
  }
  void seek(std::size_t position) {
    if (position > m_buffer.size())
      throw Format_error(m_what + ": truncated: offset " + std::to_string(position) + " is beyond the " +
                         std::to_string(m_buffer.size()) + " bytes of data");
    m_position = position;
  }
  /// \throw Format_error unless at least `n` bytes remain.
  void require(std::size_t n) const {
    if (remaining() < n)
      throw Format_error(m_what + ": truncated: need " + std::to_string(n) + " bytes at offset " +
                         std::to_string(m_position) + ", the data has " + std::to_string(m_buffer.size()));
  }
  std::size_t position() const { return m_position; }
  std::size_t remaining() const { return m_buffer.size() - m_position; }
  Endian order() const { return m_order; }
  void set_order(Endian order) { m_order = order; }
  const std::string& what() const { return m_what; }

private:
  std::string_view m_buffer;
  std::size_t m_position = 0;
  Endian m_order;
  std::string m_what;
};

} // namespace cgal_vasc::io
