// Parameter tables: one row per configuration key of a module (name, type, range, unit, one line
// of meaning), bound to the field of the module's parameter struct it sets. The struct's member
// initialisers are the defaults; the table is the single source from which the YAML reader, its
// range checks, the example YAML and the README's key reference are made (the model is PX4's
// module.yaml and ArduPilot's @Param blocks). Init-time only: nothing here runs in the loop.
//
//   struct FooParams { float gain = 1.5f; };
//   inline constexpr rt::ParamDef kFooParamTable[] = {
//       rt::param<FooParams>("gain", [](FooParams& p) -> auto& { return p.gain; }, 0.1, 10, "1/s",
//                            "loop gain"),
//   };
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace kestrel::rt {

enum class ParamKind : std::uint8_t {
  kReal,     // float or double
  kInt,      // an integer type
  kBool,
  kChoice,   // an enum: choices[i] names the enumerator with value i
  kText,     // std::string (choices, when given, are the values allowed)
  kReal2,    // two floats, e.g. Eigen::Vector2f ("[x, y]")
  kIntList,  // std::vector<int>
};

// How a number is stored (kReal, kInt, kBool, kChoice).
enum class ParamStorage : std::uint8_t { kNone, kF32, kF64, kI32, kU8, kU64, kSize, kBool };

struct ParamDef {
  const char* key;
  ParamKind kind;
  ParamStorage storage;
  void* (*ref)(void* params);  // the field inside the module's parameter struct
  double min, max;             // numbers: the accepted range (inclusive); kIntList: per element
  const char* unit;            // "" when dimensionless
  const char* doc;             // one line: what it does
  const char* const* choices;  // kChoice, kText: nullptr-terminated names, or nullptr
};

// A section of the YAML file: one module's table and where its struct lives.
template <class Config>
struct ParamSection {
  const char* name;
  const char* doc;
  std::span<const ParamDef> defs;
  void* (*params)(Config&);
};

namespace detail {
template <class T>
constexpr ParamStorage storage_of() {
  if constexpr (std::is_same_v<T, bool>) return ParamStorage::kBool;
  else if constexpr (std::is_same_v<T, float>) return ParamStorage::kF32;
  else if constexpr (std::is_same_v<T, double>) return ParamStorage::kF64;
  else if constexpr (std::is_same_v<T, int>) return ParamStorage::kI32;
  else if constexpr (std::is_same_v<T, std::size_t>) return ParamStorage::kSize;
  else if constexpr (std::is_same_v<T, std::uint64_t>) return ParamStorage::kU64;
  else if constexpr (std::is_enum_v<T> && sizeof(T) == 1) return ParamStorage::kU8;
  else if constexpr (std::is_enum_v<T> && sizeof(T) == 4) return ParamStorage::kI32;
  else return ParamStorage::kNone;
}
template <class T>
constexpr ParamKind kind_of() {
  if constexpr (std::is_same_v<T, bool>) return ParamKind::kBool;
  else if constexpr (std::is_floating_point_v<T>) return ParamKind::kReal;
  else if constexpr (std::is_integral_v<T>) return ParamKind::kInt;
  else if constexpr (std::is_enum_v<T>) return ParamKind::kChoice;
  else if constexpr (std::is_same_v<T, std::string>) return ParamKind::kText;
  else if constexpr (std::is_same_v<T, std::vector<int>>) return ParamKind::kIntList;
  else return ParamKind::kReal2;  // a fixed two-element float vector with data()
}
// F: a captureless lambda P& -> field&; default-constructible (C++20), so a plain function
// pointer can call it.
template <class P, class F>
void* erase(void* p) {
  auto& field = F{}(*static_cast<P*>(p));
  using T = std::remove_cvref_t<decltype(field)>;
  if constexpr (kind_of<T>() == ParamKind::kReal2) {
    static_assert(std::is_same_v<std::remove_cvref_t<decltype(*field.data())>, float> && sizeof(T) == 2 * sizeof(float),
                  "a kReal2 field holds two floats");
    return field.data();
  } else {
    return &field;
  }
}
template <class P, class F>
using field_t = std::remove_cvref_t<decltype(F{}(std::declval<P&>()))>;
}  // namespace detail

// A number, flag, text, list or [x, y] key.
template <class P, class F>
constexpr ParamDef param(const char* key, F, double min, double max, const char* unit, const char* doc) {
  using T = detail::field_t<P, F>;
  static_assert(!std::is_enum_v<T>, "an enum key is a choice()");
  static_assert(detail::kind_of<T>() != ParamKind::kReal2 || !std::is_arithmetic_v<T>);
  return ParamDef{key, detail::kind_of<T>(), detail::storage_of<T>(), &detail::erase<P, F>, min, max, unit, doc, nullptr};
}
// A flag or a free text key (no range).
template <class P, class F>
constexpr ParamDef param(const char* key, F f, const char* doc) {
  return param<P>(key, f, 0, 0, "", doc);
}
// An enum (choices[i] is the name of value i) or a text restricted to `choices`.
template <class P, class F>
constexpr ParamDef choice(const char* key, F, const char* const* choices, const char* doc) {
  using T = detail::field_t<P, F>;
  static_assert(std::is_enum_v<T> || std::is_same_v<T, std::string>, "choice() takes an enum or a std::string");
  return ParamDef{key, detail::kind_of<T>(), detail::storage_of<T>(), &detail::erase<P, F>, 0, 0, "", doc, choices};
}

// A number key's value (kReal, kInt, kBool, kChoice) as a double.
inline double get_number(const ParamDef& d, void* params) {
  void* v = d.ref(params);
  switch (d.storage) {
    case ParamStorage::kF32: return *static_cast<float*>(v);
    case ParamStorage::kF64: return *static_cast<double*>(v);
    case ParamStorage::kI32: return *static_cast<std::int32_t*>(v);
    case ParamStorage::kU8: return *static_cast<std::uint8_t*>(v);
    case ParamStorage::kU64: return static_cast<double>(*static_cast<std::uint64_t*>(v));
    case ParamStorage::kSize: return static_cast<double>(*static_cast<std::size_t*>(v));
    case ParamStorage::kBool: return *static_cast<bool*>(v) ? 1 : 0;
    case ParamStorage::kNone: break;
  }
  return 0;
}

// Sets a number key (the caller has checked the range and, for integers, integrality).
inline void set_number(const ParamDef& d, void* params, double x) {
  void* v = d.ref(params);
  switch (d.storage) {
    case ParamStorage::kF32: *static_cast<float*>(v) = static_cast<float>(x); break;
    case ParamStorage::kF64: *static_cast<double*>(v) = x; break;
    case ParamStorage::kI32: *static_cast<std::int32_t*>(v) = static_cast<std::int32_t>(x); break;
    case ParamStorage::kU8: *static_cast<std::uint8_t*>(v) = static_cast<std::uint8_t>(x); break;
    case ParamStorage::kU64: *static_cast<std::uint64_t*>(v) = static_cast<std::uint64_t>(x); break;
    case ParamStorage::kSize: *static_cast<std::size_t*>(v) = static_cast<std::size_t>(x); break;
    case ParamStorage::kBool: *static_cast<bool*>(v) = x != 0; break;
    case ParamStorage::kNone: break;
  }
}

inline const ParamDef* find_param(std::span<const ParamDef> defs, const char* key) {
  for (const ParamDef& d : defs) {
    const char* a = d.key;
    const char* b = key;
    while (*a != '\0' && *a == *b) ++a, ++b;
    if (*a == '\0' && *b == '\0') return &d;
  }
  return nullptr;
}

}  // namespace kestrel::rt
