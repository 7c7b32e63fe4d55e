#include "core/io.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace airlane::core {

IoError io_error(const std::string& path, const std::string& what, int err) {
  return IoError(fmt::format("{}: {} ({})", path, what, std::strerror(err)));
}

namespace {

// fsync of the directory holding `path`, so that a rename into it survives a power loss
void sync_parent_dir(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) throw io_error(dir, "cannot open directory to sync", errno);
  int rc = ::fsync(fd);
  int err = errno;
  ::close(fd);
  // some filesystems cannot fsync a directory (EINVAL): the rename is as durable as they allow
  if (rc != 0 && err != EINVAL) throw io_error(dir, "cannot sync directory", err);
}

}  // namespace

OutputFile::OutputFile(std::string path) : path_(std::move(path)) {
  if (path_ == "-") {
    f_ = stdout;
    is_stdout_ = true;
    return;
  }
  struct stat st {};
  if (::stat(path_.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) throw io_error(path_, "cannot write", EISDIR);
  if (::stat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    // a FIFO, device or socket: written in place (replacing it would destroy the node)
    f_ = std::fopen(path_.c_str(), "wb");
    if (!f_) throw io_error(path_, "cannot open for writing", errno);
    return;
  }
  tmp_ = fmt::format("{}.tmp.{}", path_, ::getpid());
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) throw io_error(path_, "cannot create", errno);
}

OutputFile::~OutputFile() {
  if (!f_ || is_stdout_) return;
  std::fclose(f_);
  if (!tmp_.empty()) std::remove(tmp_.c_str());
}

void OutputFile::write(const void* data, std::size_t n) {
  if (n && std::fwrite(data, 1, n, f_) != n) throw io_error(path_, "write failed", errno);
}

void OutputFile::commit() {
  if (std::fflush(f_) != 0) throw io_error(path_, "write failed", errno);
  if (is_stdout_) return;
  if (tmp_.empty()) {
    std::FILE* f = f_;
    f_ = nullptr;
    if (std::fclose(f) != 0) throw io_error(path_, "write failed", errno);
    return;
  }
  if (::fsync(::fileno(f_)) != 0) throw io_error(path_, "cannot sync", errno);
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) {
    int err = errno;
    std::remove(tmp_.c_str());
    throw io_error(path_, "write failed", err);
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    int err = errno;
    std::remove(tmp_.c_str());
    throw io_error(path_, "cannot rename into place", err);
  }
  sync_parent_dir(path_);
}

void write_file_atomic(const std::string& path, const std::string& content) {
  OutputFile f(path);
  f.write(content);
  f.commit();
}

int remove_stale_temporaries(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  int removed = 0;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    auto pos = name.rfind(".tmp.");
    if (pos == std::string::npos || !entry.is_regular_file(ec)) continue;
    const std::string digits = name.substr(pos + 5);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    long pid = std::stol(digits);
    if (pid == long(::getpid()) || (::kill(pid_t(pid), 0) != 0 && errno == ESRCH)) {
      if (fs::remove(entry.path(), ec)) ++removed;
    }
  }
  return removed;
}

std::string read_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw io_error(path, "cannot open", errno);
  std::string out;
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  bool bad = std::ferror(f);
  int err = errno;
  std::fclose(f);
  if (bad) throw io_error(path, "read error", err == 0 ? EIO : err);
  return out;
}

nlohmann::json parse_json(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text, nullptr, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's message carries "line L, column C"
    std::string what = e.what();
    auto pos = what.find("parse error");
    throw InputError(fmt::format("{}: {}", source, pos == std::string::npos ? what : what.substr(pos)));
  } catch (const nlohmann::json::out_of_range& e) {
    // a number beyond double's range ("number overflow parsing '1e999'"): name its line
    std::string what = e.what(), token;
    auto q = what.find('\'');
    if (q != std::string::npos) token = what.substr(q + 1, what.rfind('\'') - q - 1);
    auto at = token.empty() ? std::string::npos : text.find(token);
    std::string where = at == std::string::npos
                            ? ""
                            : fmt::format("line {}: ", 1 + std::count(text.begin(), text.begin() + long(at), '\n'));
    throw InputError(fmt::format("{}: {}number out of range: {} (expected a finite double)", source, where, token));
  }
}

}  // namespace airlane::core
