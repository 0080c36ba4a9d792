#pragma once
// The message of the fge::Error that f throws, or "" when it throws none: for tests that check
// that bad input is refused with an error naming it. Any other exception propagates (and fails).

#include <functional>
#include <string>

#include "fge/core/error.h"

namespace fge::test_support {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace fge::test_support
