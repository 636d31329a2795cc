// The one MAVLink payload codec: each message struct (messages.h, messages_gcs.h) lists its
// fields once, in wire order, in `fields(io, m)`; Writer (pack), Reader (unpack) and Sizer (the
// lengths of the message table) walk that list, so packing, unpacking and the table cannot
// disagree. Offsets are the running sum of the field sizes. Little-endian, byte by byte (no
// struct casts, no alignment or host-endianness assumptions); floats travel as their IEEE-754
// bit pattern. A char[N] member travels as N - 1 bytes (the last one holds the NUL): packing
// copies up to the NUL and zero-pads, unpacking copies N - 1 bytes and NUL-terminates. Other
// arrays travel element by element. No heap.
#pragma once
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace kestrel::hal::mavlink {

// Marks, inside a field list, where the MAVLink 2 extension fields begin.
struct Extensions {};
inline constexpr Extensions kExtensions{};

namespace wire {

template <std::size_t N>
using Bits = std::conditional_t<
    N == 1, std::uint8_t,
    std::conditional_t<N == 2, std::uint16_t, std::conditional_t<N == 4, std::uint32_t, std::uint64_t>>>;

template <typename T>
constexpr void put(std::uint8_t* p, T v) {
  const auto u = std::bit_cast<Bits<sizeof(T)>>(v);
  for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(u >> (8 * i));
}
template <typename T>
constexpr T get(const std::uint8_t* p) {
  Bits<sizeof(T)> u = 0;
  for (std::size_t i = sizeof(T); i-- > 0;) u = static_cast<Bits<sizeof(T)>>((u << 8) | p[i]);
  return std::bit_cast<T>(u);
}

// Writes the fields at increasing offsets from p.
class Writer {
 public:
  explicit constexpr Writer(std::uint8_t* p) : p_(p) {}
  template <typename... T>
  constexpr void operator()(const T&... v) {
    (field(v), ...);
  }

 private:
  constexpr void field(Extensions) {}
  template <std::size_t N>
  constexpr void field(const char (&s)[N]) {
    std::size_t i = 0;
    for (; i < N - 1 && s[i] != '\0'; ++i) p_[i] = static_cast<std::uint8_t>(s[i]);
    for (; i < N - 1; ++i) p_[i] = 0;
    p_ += N - 1;
  }
  template <typename T, std::size_t N>
  constexpr void field(const T (&a)[N]) {
    for (const T& v : a) field(v);
  }
  template <typename T>
  constexpr void field(const T& v) {
    static_assert(std::is_arithmetic_v<T>);
    put(p_, v);
    p_ += sizeof(T);
  }
  std::uint8_t* p_;
};

// Reads the fields from a payload zero-filled to the message's maximum length.
class Reader {
 public:
  explicit constexpr Reader(const std::uint8_t* p) : p_(p) {}
  template <typename... T>
  constexpr void operator()(T&... v) {
    (field(v), ...);
  }

 private:
  constexpr void field(const Extensions&) {}
  template <std::size_t N>
  constexpr void field(char (&s)[N]) {
    for (std::size_t i = 0; i < N - 1; ++i) s[i] = static_cast<char>(p_[i]);
    s[N - 1] = '\0';
    p_ += N - 1;
  }
  template <typename T, std::size_t N>
  constexpr void field(T (&a)[N]) {
    for (T& v : a) field(v);
  }
  template <typename T>
  constexpr void field(T& v) {
    static_assert(std::is_arithmetic_v<T>);
    v = get<T>(p_);
    p_ += sizeof(T);
  }
  const std::uint8_t* p_;
};

// Payload lengths of a field list, and whether its base fields are in MAVLink's wire order
// (sorted by element size, largest first; the extensions keep their own order).
struct Sizer {
  std::size_t max_len = 0;
  std::size_t min_len = 0;
  bool extensions = false;
  bool size_ordered = true;
  std::size_t last_size = 8;

  template <typename... T>
  constexpr void operator()(const T&... v) {
    (field(v), ...);
  }
  constexpr void field(Extensions) {
    extensions = true;
    min_len = max_len;
  }
  template <std::size_t N>
  constexpr void field(const char (&)[N]) {
    add(1, N - 1);
  }
  template <typename T, std::size_t N>
  constexpr void field(const T (&)[N]) {
    add(sizeof(T), sizeof(T) * N);
  }
  template <typename T>
  constexpr void field(const T&) {
    add(sizeof(T), sizeof(T));
  }
  constexpr void add(std::size_t element, std::size_t bytes) {
    if (!extensions) {
      if (element > last_size) size_ordered = false;
      last_size = element;
    }
    max_len += bytes;
  }
};

template <typename M>
constexpr Sizer layout() {
  const M m{};
  Sizer s;
  M::fields(s, m);
  if (!s.extensions) s.min_len = s.max_len;
  return s;
}

}  // namespace wire

// Writes the full (maximum-length) payload of m; p must hold wire::layout<M>().max_len bytes.
template <typename M>
constexpr void pack(const M& m, std::uint8_t* p) {
  wire::Writer w(p);
  M::fields(w, m);
}
// Reads a payload that the parser has zero-filled to the maximum length (so truncated and
// extension fields read as 0).
template <typename M>
constexpr M unpack(const std::uint8_t* p) {
  M m;
  wire::Reader r(p);
  M::fields(r, m);
  return m;
}

}  // namespace kestrel::hal::mavlink
