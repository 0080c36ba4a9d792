#pragma once
// The project's one error type: what was wrong, and with which input.
// Library code throws it; the command line turns it into one line and exit status 2.

#include <stdexcept>
#include <string>

namespace fge {

class Error : public std::runtime_error {
 public:
  // `input` names the thing that was wrong (a file path, a flag, a config key, a scene);
  // `message` says what was wrong with it.
  Error(std::string input, std::string message)
      : std::runtime_error(input.empty() ? message : input + ": " + message),
        input_(std::move(input)),
        message_(std::move(message)) {}

  const std::string& input() const { return input_; }
  const std::string& message() const { return message_; }

 private:
  std::string input_;
  std::string message_;
};

}  // namespace fge
