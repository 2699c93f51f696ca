// The one error type for bad input, carried from any stage to the CLI.
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

namespace worldsmith {

// Bad input (a spec field, a file, an option): the CLI prints what() and exits 2.
// The message is complete: "<file>: <json path>: expected <what>, got <found>".
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// " (did you mean \"x\"?)" for the closest of `choices` within a third of
// the word's length in edits, or "" when none is that close.
std::string did_you_mean(const std::string& word, const std::vector<std::string>& choices);

}  // namespace worldsmith
