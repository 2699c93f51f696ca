// The one error type for bad input, carried from any stage to the CLI.
#pragma once
#include <stdexcept>
#include <string>

namespace worldsmith {

// Bad input (a spec field, a file, an option): the CLI prints what() and exits 2.
// The message is complete: "<file>: <json path>: expected <what>, got <found>".
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace worldsmith
