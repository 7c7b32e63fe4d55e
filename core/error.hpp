// The two kinds of error a command reports, one exit code each (tools/main.cpp):
//   InputError  bad input: a file, a field, an option or a checkpoint that is wrong. Exit 2; the
//               message names the file (or option) and field and says what was expected.
//   IoError     an I/O failure: a path that cannot be opened, read, written or renamed. Exit 1; the
//               message names the path and the OS error.
#pragma once
#include <stdexcept>
#include <string>

namespace airlane::core {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "PATH: what (strerror(errno))" for the errno of the failed call
IoError io_error(const std::string& path, const std::string& what, int err);

}  // namespace airlane::core
