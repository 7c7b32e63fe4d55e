// Output files. A regular file (or a new one) is written atomically: to a temporary beside the
// target, fsync'd, renamed over it, and the directory fsync'd, so a crash, Ctrl-C or power loss
// never leaves a half-written file under the real name. A target that exists and is not a
// regular file (a FIFO, a character device, a socket) is written directly, never replaced; "-"
// is standard output.
#pragma once
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace airlane::core {

class OutputFile {
 public:
  explicit OutputFile(std::string path);  // throws IoError naming the path and the OS error
  ~OutputFile();                          // an uncommitted temporary is removed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  std::FILE* get() { return f_; }
  void write(const void* data, std::size_t n);
  void write(const std::string& s) { write(s.data(), s.size()); }
  void commit();  // flush (+ fsync, rename, directory fsync for a regular file); throws IoError

 private:
  std::string path_, tmp_;  // tmp_ empty: written in place (stream, device, stdout)
  std::FILE* f_ = nullptr;
  bool is_stdout_ = false;
};

void write_file_atomic(const std::string& path, const std::string& content);
// removes the temporaries ("NAME.tmp.PID") that a process killed mid-write (SIGKILL, power loss)
// left in `dir`, when that process is gone; returns how many
int remove_stale_temporaries(const std::string& dir);
std::string read_file(const std::string& path);  // throws IoError naming the path and the OS error
// parses JSON (comments allowed); a syntax error throws InputError "SOURCE: parse error at line L, column C: ..."
nlohmann::json parse_json(const std::string& text, const std::string& source);

}  // namespace airlane::core
