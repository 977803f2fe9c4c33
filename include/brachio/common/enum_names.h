#pragma once
/// @file One table of names per enum: how its values are spelled in files, logs and messages.
///
/// Beside each enum's declaration, in the enum's namespace:
///
///     enum class StartPose { kCeiling, kHanging };
///     inline constexpr ChoiceName<StartPose> kStartPoseNames[] = {{"ceiling", StartPose::kCeiling},
///                                                                 {"hanging", StartPose::kHanging}};
///     constexpr NameList<StartPose> Names(StartPose) noexcept { return kStartPoseNames; }
///
/// Names(E) is found by argument-dependent lookup, so NameOf(value), ParseName(text, value),
/// ParseChoice<E>(text, source, field) and ChoiceList<E>() work for every enum that has one.
/// The field visitors (common/fields.h) take the same list for a Choice field.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/common/suggest.h"

namespace brachio {

/// One spelling of an enum's value in files.
template <class E>
struct ChoiceName {
  const char* name;
  E value;
};

/// A view of an enum's names, in the order messages list them: a table (an array of
/// ChoiceName with static storage). There is no braced-list form: a view of a braced list
/// would outlive the list.
template <class E>
class NameList {
 public:
  /// The same type, spelled so that a parameter of it does not take part in deducing E.
  using Self = NameList;

  template <std::size_t N>
  constexpr NameList(const ChoiceName<E> (&names)[N]) noexcept : begin_(names), end_(names + N) {}  // NOLINT: implicit

  constexpr const ChoiceName<E>* begin() const noexcept { return begin_; }
  constexpr const ChoiceName<E>* end() const noexcept { return end_; }
  constexpr std::size_t size() const noexcept { return static_cast<std::size_t>(end_ - begin_); }

 private:
  const ChoiceName<E>* begin_;
  const ChoiceName<E>* end_;
};

/// The name of `value` in its enum's table (Names(E)); `unknown` for a value the table lacks.
template <class E>
constexpr const char* NameOf(E value, const char* unknown = "unknown") noexcept {
  for (const ChoiceName<E>& n : Names(value)) {
    if (n.value == value) return n.name;
  }
  return unknown;
}

/// Sets `value` to the value named `text` (exactly, case-sensitive); false, leaving `value`
/// alone, when there is none.
template <class E>
bool ParseName(std::string_view text, E& value) noexcept {
  for (const ChoiceName<E>& n : Names(value)) {
    if (text == n.name) {
      value = n.value;
      return true;
    }
  }
  return false;
}

/// The names for a message, in table order: "a or b or c", or with `separator` ", " "a, b or c".
template <class E>
std::string ChoiceList(NameList<E> names, const char* separator = " or ") {
  std::string out;
  std::size_t i = 0;
  for (const ChoiceName<E>& n : names) {
    if (i > 0) out += i + 1 == names.size() ? " or " : separator;
    out += n.name;
    ++i;
  }
  return out;
}

/// ChoiceList of E's table (Names(E)).
template <class E>
std::string ChoiceList(const char* separator = " or ") {
  return ChoiceList<E>(Names(E{}), separator);
}

/// The names of a table, for NearestName and DidYouMean (common/suggest.h).
template <class E>
std::vector<std::string> NamesOf(NameList<E> names) {
  std::vector<std::string> out;
  for (const ChoiceName<E>& n : names) out.emplace_back(n.name);
  return out;
}

/// The value of E named `text`; throws InputError(source, field, "'text': expected " +
/// ChoiceList<E>(separator)), with the nearest name when one is near ("did you mean"), otherwise.
template <class E>
E ParseChoice(const std::string& text, const std::string& source, const std::string& field = "",
              const char* separator = " or ") {
  E value{};
  if (!ParseName(text, value)) {
    throw InputError(source, field,
                     "'" + text + "': expected " + ChoiceList<E>(separator) + DidYouMean(text, NamesOf<E>(Names(E{}))));
  }
  return value;
}

}  // namespace brachio
