// Files are written atomically: to a temporary beside the target, fsync'd, then renamed over it,
// so a crash or Ctrl-C never leaves a half-written file under the real name.
#pragma once
#include <cstdio>
#include <stdexcept>
#include <string>

namespace airlane::core {

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // an uncommitted file is removed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::FILE* get() { return f_; }
  void write(const void* data, std::size_t n);
  void write(const std::string& s) { write(s.data(), s.size()); }
  void commit();  // flush, fsync, rename; throws IoError naming the file

 private:
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
};

void write_file_atomic(const std::string& path, const std::string& content);
std::string read_file(const std::string& path);  // throws IoError naming the file

}  // namespace airlane::core
