#pragma once
/// @file The outcome a job reports beside its numbers: a code — a short stable name, "ok" only when the
/// result is right — and a message in words saying why it is not (empty when ok). Each area keeps its
/// own enum of codes (RiccatiStatus, TuneStatus, ...); its results give them in this one shape, and the
/// job layer writes it as two JSON keys, "status" and "message".
#include <string>
#include <utility>

namespace flexarm {

struct Status {
  std::string code{"ok"};
  std::string message;
  bool ok() const { return code == "ok"; }
};

/// A status from an area's enum (anything to_string names).
template <class Code>
Status status_of(Code code, std::string message = {}) {
  return Status{to_string(code), std::move(message)};
}

}  // namespace flexarm
