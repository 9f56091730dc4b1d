#pragma once

// RETURN_IF_ERROR / ASSIGN_OR_RETURN: Debian 12's abseil (20220623) ships no
// status_macros.h, so vantage defines the two it needs here, once.

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define VANTAGE_CONCAT_INNER_(a, b) a##b
#define VANTAGE_CONCAT_(a, b) VANTAGE_CONCAT_INNER_(a, b)

// Evaluates `expr` (an absl::Status) and returns it from the calling function
// if it is not OK.
#define RETURN_IF_ERROR(expr)                \
  do {                                       \
    ::absl::Status vantage_status_ = (expr); \
    if (!vantage_status_.ok()) {             \
      return vantage_status_;                \
    }                                        \
  } while (false)

// `ASSIGN_OR_RETURN(auto x, Foo());` evaluates Foo() (an absl::StatusOr<T>);
// returns its status if not OK, else moves the value into the declaration.
#define ASSIGN_OR_RETURN(lhs, expr)                                           \
  VANTAGE_ASSIGN_OR_RETURN_IMPL_(VANTAGE_CONCAT_(vantage_or_, __LINE__), lhs, \
                                 expr)

#define VANTAGE_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                   \
  if (!tmp.ok()) {                                     \
    return std::move(tmp).status();                    \
  }                                                    \
  lhs = std::move(tmp).value()
